#pragma once
// Reading a touchline log (docs/log-format.md): what it holds, for `touchline log info`
// and for a replay, and each device's records in order.

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "touchline/hal/error.hpp"
#include "touchline/recording/log_schema.hpp"
#include "touchline/recording/recorder.hpp"

namespace touchline::recording {

struct LogDevice {
  int id = 0;
  std::string role;
  std::string kind;
  std::string backend;        // that recorded it
  std::string board_backend;  // the backend the board file names (differs under --sim)
  std::string facts;          // JSON
  std::uint64_t records = 0;
  std::uint64_t stored_bytes = 0;  // args and results as stored
  std::uint64_t raw_bytes = 0;     // args and results before compression
  std::uint64_t frames = 0;        // compressed results (a camera's frames)
  std::uint64_t errors = 0;        // records of calls that failed
  std::int64_t first_ns = 0;       // the span of its records, relative to t0
  std::int64_t last_ns = 0;
};

class LogFile {
 public:
  // Opens and checks a log: an SQLite database with touchline's application id, a schema
  // version this program reads, and its tables. Throws LogError saying what was
  // expected and what was found.
  explicit LogFile(const std::string& path);
  ~LogFile();
  LogFile(const LogFile&) = delete;
  LogFile& operator=(const LogFile&) = delete;

  const std::string& path() const { return path_; }
  // A meta value; empty when the log has none.
  std::string meta(const std::string& key) const;
  const std::map<std::string, std::string>& meta_table() const { return meta_; }
  // A meta value as a number: 0 when the log has none; LogError naming the key and what
  // was found when it is not one (a damaged or hand-edited log).
  std::int64_t meta_integer(const std::string& key) const;
  std::uint64_t meta_unsigned(const std::string& key) const;
  double meta_number(const std::string& key) const;
  // Whether the recording run ended (a killed run's log is not complete).
  bool complete() const { return meta("complete") == "1"; }
  // Up to where every device's records are in the log, relative to t0.
  std::int64_t recorded_through_ns() const;
  const std::vector<StoredFile>& files() const { return files_; }
  const std::vector<LogDevice>& devices() const { return devices_; }
  const LogDevice* device(const std::string& role) const;

 private:
  std::string path_;
  std::map<std::string, std::string> meta_;
  std::vector<StoredFile> files_;
  std::vector<LogDevice> devices_;
};

// What a log holds, for people: the run, then a line per device.
std::string describe_log(const LogFile& log);

// One record as read back; the result is inflated when it was stored compressed.
struct LogRecord {
  std::int64_t seq = 0;
  std::int64_t t_ns = 0;
  std::optional<Call> call;  // nullopt: a number this program does not know
  std::int64_t call_number = 0;
  std::vector<std::byte> args;
  std::optional<hal::ErrorCode> error;
  std::string error_code;  // as stored
  std::string error_message;
  std::vector<std::byte> result;
};

// A device's records in sequence order, through a connection of its own (replay devices
// are called from the executive's threads).
class RecordCursor {
 public:
  RecordCursor(const std::string& path, int device);
  ~RecordCursor();
  RecordCursor(const RecordCursor&) = delete;
  RecordCursor& operator=(const RecordCursor&) = delete;
  // The next record into `out`, reusing its buffers; false after the last. Throws LogError.
  bool next(LogRecord& out);

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

// A call's arguments for people ("0.5, -0.25, 0" for wheel speeds).
std::string describe_args(Call call, std::span<const std::byte> args);

}  // namespace touchline::recording
