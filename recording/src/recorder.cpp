#include "touchline/recording/recorder.hpp"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "sqlite.hpp"

namespace touchline::recording {

namespace {

constexpr std::int64_t kCommitEveryNs = 1'000'000'000;  // a transaction per second of robot time
// Frames are deflated at zlib's fastest level; after the delta filter, by Huffman coding
// alone: on the simulated cameras' noisy YUYV frames that packs 2.7:1 against plain level
// 1's 2.2:1 (and level 6's 2.4:1), in less than half the time (docs/log-format.md).
constexpr int kDeflateLevel = 1;

// One deflate stream, reset for each result.
class Deflater {
 public:
  explicit Deflater(int strategy) {
    if (deflateInit2(&z_, kDeflateLevel, Z_DEFLATED, 15, 8, strategy) != Z_OK) throw LogError("zlib: deflateInit2 failed");
  }
  ~Deflater() { deflateEnd(&z_); }
  Deflater(const Deflater&) = delete;
  Deflater& operator=(const Deflater&) = delete;

  // Deflates `in` into `out` (grown as needed); the stored length.
  std::size_t run(std::span<const std::byte> in, std::vector<std::byte>& out) {
    deflateReset(&z_);
    const auto bound = deflateBound(&z_, static_cast<uLong>(in.size()));
    if (out.size() < bound) out.resize(bound);
    z_.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(in.data()));
    z_.avail_in = static_cast<uInt>(in.size());
    z_.next_out = reinterpret_cast<Bytef*>(out.data());
    z_.avail_out = static_cast<uInt>(out.size());
    if (deflate(&z_, Z_FINISH) != Z_STREAM_END) return 0;
    return static_cast<std::size_t>(z_.total_out);
  }

 private:
  z_stream z_{};
};

constexpr const char* kSchema = R"sql(
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE files (path TEXT PRIMARY KEY, what TEXT NOT NULL, content BLOB NOT NULL);
CREATE TABLE devices (
  id INTEGER PRIMARY KEY, role TEXT NOT NULL UNIQUE, kind TEXT NOT NULL, backend TEXT NOT NULL,
  board_backend TEXT NOT NULL, facts TEXT NOT NULL DEFAULT '{}');
CREATE TABLE records (
  device INTEGER NOT NULL REFERENCES devices(id), seq INTEGER NOT NULL, t_ns INTEGER NOT NULL,
  call INTEGER NOT NULL, args BLOB NOT NULL, error_code TEXT, error_message TEXT,
  result BLOB NOT NULL, encoding TEXT NOT NULL, raw_size INTEGER NOT NULL,
  PRIMARY KEY (device, seq));
)sql";

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::array<char, 32> buf{};
  std::strftime(buf.data(), buf.size(), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf.data();
}

std::string exact(double v) {
  std::array<char, 32> buf{};
  std::snprintf(buf.data(), buf.size(), "%.17g", v);
  return buf.data();
}

}  // namespace

// A queued call, followed in the ring by its args, its error message and its result.
struct Recorder::EntryHeader {
  std::uint32_t device = 0;
  std::uint8_t call = 0;  // 0: the device's facts (args hold the JSON)
  std::uint8_t deflate = 0;
  std::uint8_t delta = 0;
  std::uint8_t has_error = 0;
  std::uint8_t error_code = 0;
  std::int64_t t_ns = 0;  // relative to t0
  std::uint64_t seq = 0;
  std::uint32_t args_size = 0;
  std::uint32_t message_size = 0;
  std::uint32_t result_size = 0;
};

// The writer thread's side: the connection, its statements and its counts.
class Recorder::Writer {
 public:
  Writer(const std::string& path)
      : db(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX) {}

  sql::Database db;
  std::unique_ptr<sql::Statement> insert_record;
  std::unique_ptr<sql::Statement> update_facts;
  std::unique_ptr<sql::Statement> set_meta;
  RecordStats stats;
  std::int64_t next_commit_ns = kCommitEveryNs;
  std::vector<std::byte> entry;       // one entry copied out of the ring
  std::vector<std::byte> filtered;    // its result through the delta filter
  std::vector<std::byte> compressed;  // and deflated
  Deflater plain{Z_DEFAULT_STRATEGY};
  Deflater huffman{Z_HUFFMAN_ONLY};

  void meta(std::string_view key, std::string_view value) {
    set_meta->bind(1, key);
    set_meta->bind(2, value);
    set_meta->run();
  }

  // Commits what came before `t_ns`'s second, noting how far the log is whole.
  void commit_through(std::int64_t through_ns) {
    meta("recorded_through_ns", std::to_string(through_ns));
    db.exec("COMMIT");
    ++stats.commits;
    db.exec("BEGIN");
  }

  void write(const EntryHeader& h) {
    const std::byte* p = entry.data();
    const std::span<const std::byte> args(p, h.args_size);
    const std::string_view message(reinterpret_cast<const char*>(p + h.args_size), h.message_size);
    const std::span<const std::byte> result(p + h.args_size + h.message_size, h.result_size);
    if (h.call == 0) {
      update_facts->bind(1, std::string_view(reinterpret_cast<const char*>(args.data()), args.size()));
      update_facts->bind(2, static_cast<std::int64_t>(h.device));
      update_facts->run();
      return;
    }
    if (h.t_ns >= next_commit_ns) {
      commit_through(next_commit_ns);
      next_commit_ns = (h.t_ns / kCommitEveryNs + 1) * kCommitEveryNs;
    }
    std::span<const std::byte> stored = result;
    if (h.deflate != 0) {
      std::span<const std::byte> in = result;
      if (h.delta != 0) {
        if (filtered.size() < result.size()) filtered.resize(result.size());
        const std::size_t d = std::min<std::size_t>(h.delta, result.size());
        std::copy_n(result.data(), d, filtered.data());
        for (std::size_t i = d; i < result.size(); ++i) {
          filtered[i] = static_cast<std::byte>(std::to_integer<unsigned>(result[i]) - std::to_integer<unsigned>(result[i - d]));
        }
        in = std::span<const std::byte>(filtered.data(), result.size());
      }
      const std::size_t size = (h.delta != 0 ? huffman : plain).run(in, compressed);
      if (size == 0) {
        throw LogError(db.path() + ": zlib could not compress a frame of " + std::to_string(result.size()) + " bytes");
      }
      stored = std::span<const std::byte>(compressed.data(), size);
      ++stats.frames;
      stats.frame_raw_bytes += result.size();
      stats.frame_stored_bytes += size;
    }
    auto& s = *insert_record;
    s.bind(1, static_cast<std::int64_t>(h.device));
    s.bind(2, static_cast<std::int64_t>(h.seq));
    s.bind(3, h.t_ns);
    s.bind(4, static_cast<std::int64_t>(h.call));
    s.bind_blob(5, args);
    if (h.has_error != 0) {
      s.bind(6, hal::to_string(static_cast<hal::ErrorCode>(h.error_code)));
      s.bind(7, message);
    } else {
      s.bind_null(6);
      s.bind_null(7);
    }
    s.bind_blob(8, stored);
    s.bind(9, encoding_name({h.deflate != 0, h.delta}));
    s.bind(10, static_cast<std::int64_t>(result.size()));
    s.run();
    ++stats.records;
    stats.stored_bytes += args.size() + stored.size();
  }
};

Recorder::Recorder(const std::string& path, const LogHeader& header, bool wait_when_full, std::size_t queue_bytes)
    : wait_when_full_(wait_when_full),
      base_period_us_(header.base_period_us),
      ring_(std::make_unique_for_overwrite<std::byte[]>(queue_bytes)),
      ring_size_(queue_bytes) {
  std::error_code ec;
  std::filesystem::remove(path, ec);
  std::filesystem::remove(path + "-wal", ec);
  std::filesystem::remove(path + "-shm", ec);
  writer_ = std::make_unique<Writer>(path);
  auto& db = writer_->db;
  // WAL: a commit is on disk once COMMIT returns, and a killed process loses nothing
  // committed (synchronous NORMAL risks the last commits on a power cut only).
  db.exec("PRAGMA journal_mode=WAL");
  db.exec("PRAGMA synchronous=NORMAL");
  db.exec(("PRAGMA application_id=" + std::to_string(kApplicationId)).c_str());
  db.exec(("PRAGMA user_version=" + std::to_string(kSchemaVersion)).c_str());
  db.exec("BEGIN");
  db.exec(kSchema);
  writer_->set_meta = std::make_unique<sql::Statement>(db, "INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)");
  writer_->insert_record = std::make_unique<sql::Statement>(
      db, "INSERT INTO records (device, seq, t_ns, call, args, error_code, error_message, result, encoding, raw_size) "
          "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  writer_->update_facts = std::make_unique<sql::Statement>(db, "UPDATE devices SET facts = ? WHERE id = ?");
  auto& w = *writer_;
  w.meta("format", "touchline-log");
  w.meta("schema_version", std::to_string(kSchemaVersion));
  w.meta("touchline_version", header.touchline_version);
  w.meta("board_file", header.board_file);
  w.meta("board_name", header.board_name);
  w.meta("simulate", nlohmann::json(header.simulate).dump());
  w.meta("seed", std::to_string(header.seed));
  w.meta("base_period_us", std::to_string(header.base_period_us));
  w.meta("duration_s", exact(header.duration_s));
  w.meta("time_mode", header.virtual_time ? "virtual" : "real");
  w.meta("started_utc", utc_now());
  if (!header.route.empty()) w.meta("route", header.route);
  w.meta("complete", "0");
  w.meta("recorded_through_ns", "0");
  sql::Statement file(db, "INSERT INTO files (path, what, content) VALUES (?, ?, ?)");
  for (const auto& f : header.files) {
    file.bind(1, f.path);
    file.bind(2, f.what);
    file.bind_blob(3, std::as_bytes(std::span(f.content.data(), f.content.size())));
    file.run();
  }
}

Recorder::~Recorder() {
  {
    const std::lock_guard lock(mutex_);
    closing_ = true;
  }
  has_data_.notify_all();
  if (thread_.joinable()) thread_.join();
}

const std::string& Recorder::path() const { return writer_->db.path(); }

int Recorder::add_device(const std::string& role, std::string_view kind, const std::string& backend,
                         const std::string& board_backend) {
  sql::Statement s(writer_->db, "INSERT INTO devices (id, role, kind, backend, board_backend) VALUES (?, ?, ?, ?, ?)");
  const auto id = static_cast<int>(next_seq_.size()) + 1;
  s.bind(1, static_cast<std::int64_t>(id));
  s.bind(2, role);
  s.bind(3, kind);
  s.bind(4, backend);
  s.bind(5, board_backend);
  s.run();
  next_seq_.push_back(0);
  return id;
}

void Recorder::set_facts(int device, const std::string& json) {
  if (!thread_.joinable()) {
    writer_->update_facts->bind(1, json);
    writer_->update_facts->bind(2, static_cast<std::int64_t>(device));
    writer_->update_facts->run();
    return;
  }
  EntryHeader h;
  h.device = static_cast<std::uint32_t>(device);
  h.args_size = static_cast<std::uint32_t>(json.size());
  const std::array<std::span<const std::byte>, 1> parts = {std::as_bytes(std::span(json.data(), json.size()))};
  // Facts are never dropped: a replay needs them.
  std::unique_lock lock(mutex_);
  const std::size_t need = sizeof h + json.size();
  has_space_.wait(lock, [&] { return ring_size_ - used_ >= need || ring_size_ == 0; });
  if (ring_size_ == 0) return;  // the writer failed; finish() reports it
  (void)push(h, parts);
  lock.unlock();
  has_data_.notify_one();
}

void Recorder::begin(hal::Timestamp t0) {
  t0_ = t0;
  writer_->meta("t0_ns", std::to_string(t0.ns));
  writer_->db.exec("COMMIT");  // the header is on disk before the first record
  writer_->db.exec("BEGIN");
  thread_ = std::thread([this] { writer_loop(); });
}

void Recorder::copy_in(std::span<const std::byte> bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const std::size_t n = std::min(bytes.size() - done, ring_size_ - head_);
    std::memcpy(ring_.get() + head_, bytes.data() + done, n);
    head_ = (head_ + n) % ring_size_;
    done += n;
  }
  used_ += bytes.size();
}

// Under the lock, with the space checked.
bool Recorder::push(const EntryHeader& header, std::span<const std::span<const std::byte>> parts) {
  copy_in(std::as_bytes(std::span(&header, 1)));
  for (const auto& part : parts) copy_in(part);
  return true;
}

void Recorder::record(int device, Call call, hal::Timestamp at, std::span<const std::byte> args,
                      const hal::Error* error, std::span<const std::byte> result_head,
                      std::span<const std::byte> result_body, Encoding encoding) {
  EntryHeader h;
  h.device = static_cast<std::uint32_t>(device);
  h.call = static_cast<std::uint8_t>(call);
  h.deflate = encoding.deflate ? 1 : 0;
  h.delta = encoding.deflate ? encoding.delta : 0;
  h.t_ns = (at - t0_).count();
  h.args_size = static_cast<std::uint32_t>(args.size());
  const std::string_view message = error != nullptr ? error->message() : std::string_view();
  if (error != nullptr) {
    h.has_error = 1;
    h.error_code = static_cast<std::uint8_t>(error->code());
    h.message_size = static_cast<std::uint32_t>(message.size());
  }
  h.result_size = static_cast<std::uint32_t>(result_head.size() + result_body.size());
  const std::array<std::span<const std::byte>, 4> parts = {args, std::as_bytes(std::span(message.data(), message.size())),
                                                           result_head, result_body};
  const std::size_t need = sizeof h + args.size() + message.size() + h.result_size;
  std::unique_lock lock(mutex_);
  auto& seq = next_seq_[static_cast<std::size_t>(device - 1)];
  h.seq = seq++;  // a dropped record leaves its number unused
  if (ring_size_ - used_ < need) {
    if (!wait_when_full_ || need > ring_size_ || closing_) {
      ++dropped_;
      return;
    }
    ++waits_;
    has_space_.wait(lock, [&] { return ring_size_ - used_ >= need || closing_; });
    if (closing_) {
      ++dropped_;
      return;
    }
  }
  (void)push(h, parts);
  lock.unlock();
  has_data_.notify_one();
}

void Recorder::writer_loop() {
  auto& w = *writer_;
  try {
    for (;;) {
      EntryHeader h;
      {
        std::unique_lock lock(mutex_);
        has_data_.wait(lock, [&] { return used_ > 0 || closing_; });
        if (used_ == 0) break;
        const auto copy_out = [&](std::byte* to, std::size_t n) {
          std::size_t done = 0;
          while (done < n) {
            const std::size_t k = std::min(n - done, ring_size_ - tail_);
            std::memcpy(to + done, ring_.get() + tail_, k);
            tail_ = (tail_ + k) % ring_size_;
            done += k;
          }
          used_ -= n;
        };
        copy_out(reinterpret_cast<std::byte*>(&h), sizeof h);
        const std::size_t body = std::size_t{h.args_size} + h.message_size + h.result_size;
        if (w.entry.size() < body) w.entry.resize(body);
        copy_out(w.entry.data(), body);
      }
      has_space_.notify_all();
      w.write(h);
    }
    w.db.exec("COMMIT");
    ++w.stats.commits;
  } catch (const LogError& e) {
    const std::lock_guard lock(mutex_);
    writer_failure_ = e.what();
    // Nothing more can be written: let the producers go on without the log.
    used_ = 0;
    head_ = tail_ = 0;
    wait_when_full_ = false;
    ring_.reset();
    ring_size_ = 0;
    has_space_.notify_all();
  }
}

void Recorder::finish(const LogEnd& end) {
  {
    const std::lock_guard lock(mutex_);
    closing_ = true;
  }
  has_data_.notify_all();
  if (thread_.joinable()) thread_.join();
  if (!writer_failure_.empty()) throw LogError(writer_failure_);
  auto& w = *writer_;
  w.db.exec("BEGIN");
  w.meta("complete", "1");
  w.meta("ticks", std::to_string(end.ticks));
  w.meta("played_s", exact(end.duration_s));
  w.meta("recorded_through_ns", std::to_string(static_cast<std::int64_t>(end.ticks) * base_period_us_ * 1000));
  w.meta("trace_hash", end.trace_hash);
  w.meta("wall_time_s", exact(end.wall_time_s));
  w.meta("slips", std::to_string(end.slips));
  w.meta("overruns", std::to_string(end.overruns));
  if (end.stopped_on_request) {
    w.meta("stopped_on_request", "1");
    w.meta("stop_signal", std::to_string(end.stop_signal));
  }
  w.meta("dropped_records", std::to_string(dropped_));
  w.meta("ended_utc", utc_now());
  w.db.exec("COMMIT");
  // One self-contained file from here on.
  w.db.exec("PRAGMA journal_mode=DELETE");
}

RecordStats Recorder::stats() const {
  const std::lock_guard lock(mutex_);
  // The writer's counts are its own until it has been joined.
  RecordStats s = thread_.joinable() ? RecordStats{} : writer_->stats;
  s.dropped = dropped_;
  s.waits = waits_;
  return s;
}

}  // namespace touchline::recording
