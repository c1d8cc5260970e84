#pragma once
// Writes a touchline log (docs/log-format.md). The recording devices hand each call to
// record(), which copies it into a queue preallocated at construction and returns: the
// control loop does no SQLite I/O and no allocation. A writer thread compresses frames,
// inserts the records and commits a transaction for every second of robot time, so that
// a run killed while recording leaves a log readable up to its last whole second (the
// database is in WAL mode while the run goes; finish() leaves a single file).
//
// When the queue is full, record() waits for the writer in virtual time (nothing is
// lost: robot time does not pass while it waits), and on the real clock drops the record
// and counts it: a robot must not be late for its log. A dropped record leaves a gap in
// its device's sequence numbers, which a replay reports.

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "touchline/hal/error.hpp"
#include "touchline/hal/time.hpp"
#include "touchline/recording/log_schema.hpp"

namespace touchline::recording {

// A file the run read, stored so that a replay needs nothing but the log.
struct StoredFile {
  std::string path;  // relative to the board file's directory ("fields/ballblaster.toml")
  std::string what;  // "board", "field" or "beside" (a file the board names)
  std::string content;
};

// What the log says about the run before it starts.
struct LogHeader {
  std::string touchline_version;
  std::string board_file;  // as given to `touchline run`
  std::string board_name;
  std::vector<std::string> simulate;  // the roles --sim switched
  std::uint64_t seed = 0;
  std::int64_t base_period_us = 0;
  double duration_s = 0.0;  // asked for
  bool virtual_time = true;
  std::vector<StoredFile> files;  // the board's first
  std::string route;  // JSON: the route --path gave instead of the board's; empty: none
};

// What the log says about the run once it has ended.
struct LogEnd {
  std::uint64_t ticks = 0;
  double duration_s = 0.0;  // played (an overrun with policy stop may end a run early)
  std::string trace_hash;
  double wall_time_s = 0.0;
  std::uint64_t slips = 0;     // real clock: ticks skipped (a replay in virtual time does not skip them)
  std::uint64_t overruns = 0;
  // A stop request (SIGTERM) ended the run before tick `ticks`, with this cause (a signal
  // number): a replay makes the same request there, so that the safe stop's calls come again.
  bool stopped_on_request = false;
  int stop_signal = 0;
};

struct RecordStats {
  std::uint64_t records = 0;
  std::uint64_t stored_bytes = 0;  // args and results as stored (frames compressed)
  std::uint64_t frames = 0;
  std::uint64_t frame_raw_bytes = 0;
  std::uint64_t frame_stored_bytes = 0;
  std::uint64_t dropped = 0;       // real clock only: the queue was full
  std::uint64_t waits = 0;         // virtual time: record() waited for the writer
  std::uint64_t commits = 0;
};

class Recorder {
 public:
  // Creates `path` (replacing a file there) and writes the header. Throws LogError.
  // `wait_when_full`: virtual time (see above).
  Recorder(const std::string& path, const LogHeader& header, bool wait_when_full,
           std::size_t queue_bytes = std::size_t{32} << 20);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // Before begin(): a device, numbered from 1 in the order added.
  int add_device(const std::string& role, std::string_view kind, const std::string& backend,
                 const std::string& board_backend);
  // The device's constant facts (geometry, limits, format) as JSON text; may be given
  // again once it has started (a camera's format after configure).
  void set_facts(int device, const std::string& json);

  // Tick 0: times in the log are relative to it. Starts the writer thread (records
  // made before wait in the queue).
  void begin(hal::Timestamp t0);
  hal::Timestamp t0() const { return t0_; }

  // One call of a device made at `at` (the caller's logical time). The result is
  // result_head followed by result_body (a frame's fields, then its pixels), stored as
  // `encoding` says (the writer thread deflates). `error` is the call's error, or null when it succeeded.
  void record(int device, Call call, hal::Timestamp at, std::span<const std::byte> args, const hal::Error* error,
              std::span<const std::byte> result_head, std::span<const std::byte> result_body = {},
              Encoding encoding = {});

  // Writes what is queued and the end of the run, and closes the file. Throws LogError.
  void finish(const LogEnd& end);
  const std::string& path() const;
  // Complete after finish(); dropped and waits at any time.
  RecordStats stats() const;

 private:
  class Writer;
  struct EntryHeader;
  bool push(const EntryHeader& header, std::span<const std::span<const std::byte>> parts);
  void copy_in(std::span<const std::byte> bytes);
  void writer_loop();

  std::unique_ptr<Writer> writer_;
  bool wait_when_full_;
  std::int64_t base_period_us_;
  hal::Timestamp t0_;

  // The queue: a ring of bytes, entries back to back (they wrap).
  mutable std::mutex mutex_;
  std::condition_variable has_data_;
  std::condition_variable has_space_;
  std::unique_ptr<std::byte[]> ring_;  // not zeroed: its pages are touched as it fills
  std::size_t ring_size_;
  std::size_t head_ = 0;  // where the next entry is written
  std::size_t tail_ = 0;  // where the writer reads
  std::size_t used_ = 0;
  bool closing_ = false;
  std::vector<std::uint64_t> next_seq_;  // per device, by id
  std::uint64_t dropped_ = 0;
  std::uint64_t waits_ = 0;
  std::thread thread_;
  std::string writer_failure_;  // the writer thread's LogError, rethrown by finish()
};

}  // namespace touchline::recording
