#include "touchline/recording/log_file.hpp"

#include <zlib.h>

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <type_traits>

#include "sqlite.hpp"
#include "touchline/recording/payload.hpp"

namespace touchline::recording {

namespace {

// The largest result a record may inflate to: a 4K camera frame in RGB24 is 25 MB. A
// raw_size beyond it is a damaged log, not a reason to allocate gigabytes.
constexpr std::int64_t kMaxRawRecordBytes = 64LL << 20;

constexpr std::string_view kSqliteMagic{"SQLite format 3\0", 16};

std::string hex32(std::uint32_t v) {
  std::array<char, 16> buf{};
  std::snprintf(buf.data(), buf.size(), "0x%08x", v);
  return buf.data();
}

// The first bytes of a file that is not a database, readable ("PNG\r\n", "# a board").
std::string show_start(std::string_view bytes) {
  if (bytes.empty()) return "an empty file";
  std::string out = "a file starting \"";
  for (const char c : bytes.substr(0, 16)) {
    if (c >= 0x20 && c < 0x7f && c != '"') {
      out += c;
    } else {
      std::array<char, 8> buf{};
      std::snprintf(buf.data(), buf.size(), "\\x%02x", static_cast<unsigned char>(c));
      out += buf.data();
    }
  }
  return out + "\"";
}

std::uint32_t big_endian(const std::string& h, std::size_t at, std::size_t n) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < n; ++i) v = (v << 8) | static_cast<unsigned char>(h[at + i]);
  return v;
}

// What can be told from the file's bytes before SQLite reads it: that it is an SQLite
// database at all, and (without a -wal beside it) that it is as long as its header says.
void check_header(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw LogError(path + ": no such log file");
  const auto size = std::filesystem::file_size(path, ec);
  const bool has_wal = std::filesystem::exists(path + "-wal", ec);
  if (size == 0 && has_wal) return;  // a run killed before its first checkpoint: all in the -wal
  std::ifstream in(path, std::ios::binary);
  std::string header(100, '\0');
  in.read(header.data(), static_cast<std::streamsize>(header.size()));
  header.resize(static_cast<std::size_t>(in.gcount()));
  if (header.size() < kSqliteMagic.size() || header.compare(0, kSqliteMagic.size(), kSqliteMagic) != 0) {
    throw LogError(path + ": not a touchline log: expected an SQLite 3 database (a file starting \"SQLite format 3\"), found " +
                   show_start(header));
  }
  if (header.size() < 100) {
    throw LogError(path + ": cut short: an SQLite database has a 100-byte header, the file has " +
                   std::to_string(size) + " bytes");
  }
  const std::uint32_t app = big_endian(header, 68, 4);
  if (app != static_cast<std::uint32_t>(kApplicationId) && !has_wal) {
    throw LogError(path + ": not a touchline log: expected an SQLite database with application_id " +
                   hex32(static_cast<std::uint32_t>(kApplicationId)) + " (\"TLOG\"), found one with application_id " +
                   hex32(app));
  }
  std::uint64_t page_size = big_endian(header, 16, 2);
  if (page_size == 1) page_size = 65536;
  const std::uint32_t pages = big_endian(header, 28, 4);
  const bool pages_valid = big_endian(header, 24, 4) == big_endian(header, 92, 4);
  if (!has_wal && pages_valid && size < page_size * pages) {
    throw LogError(path + ": cut short: its header says " + std::to_string(pages) + " pages of " +
                   std::to_string(page_size) + " bytes (" + std::to_string(page_size * pages) +
                   " bytes), the file has " + std::to_string(size) + " bytes");
  }
}

std::int64_t pragma(sql::Database& db, const char* name) {
  sql::Statement s(db, name);
  return s.step() ? s.integer(0) : 0;
}

bool has_table(sql::Database& db, const char* name) {
  sql::Statement s(db, "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = ?");
  s.bind(1, std::string_view(name));
  return s.step();
}

std::string format_bytes(std::uint64_t n) {
  std::array<char, 32> buf{};
  if (n >= 10'000'000) {
    std::snprintf(buf.data(), buf.size(), "%.1f MB", static_cast<double>(n) / 1e6);
  } else if (n >= 10'000) {
    std::snprintf(buf.data(), buf.size(), "%.1f kB", static_cast<double>(n) / 1e3);
  } else {
    std::snprintf(buf.data(), buf.size(), "%llu B", static_cast<unsigned long long>(n));
  }
  return buf.data();
}

}  // namespace

LogFile::LogFile(const std::string& path) : path_(path) {
  check_header(path);
  sql::Database db(path, SQLITE_OPEN_READONLY);
  const auto app = pragma(db, "PRAGMA application_id");
  if (app != kApplicationId) {
    throw LogError(path + ": not a touchline log: expected an SQLite database with application_id " +
                   hex32(static_cast<std::uint32_t>(kApplicationId)) + " (\"TLOG\"), found one with application_id " +
                   hex32(static_cast<std::uint32_t>(app)));
  }
  const auto version = pragma(db, "PRAGMA user_version");
  if (version > kSchemaVersion) {
    throw LogError(path + ": a touchline log of schema version " + std::to_string(version) +
                   ", newer than this touchline reads (version " + std::to_string(kSchemaVersion) +
                   "): replay it with the touchline that recorded it, or a newer one");
  }
  if (version < 1) throw LogError(path + ": a touchline log without a schema version (user_version 0): not written by touchline");
  for (const char* table : {"meta", "files", "devices", "records"}) {
    if (!has_table(db, table)) {
      throw LogError(path + ": a touchline log of schema version " + std::to_string(version) +
                     " must have a table '" + table + "', and this one has none (damaged?)");
    }
  }
  {
    sql::Statement s(db, "SELECT key, value FROM meta");
    while (s.step()) meta_[s.text(0)] = s.text(1);
  }
  if (meta("format") != "touchline-log") {
    throw LogError(path + ": not a touchline log: expected meta format = 'touchline-log', found '" + meta("format") + "'");
  }
  {
    sql::Statement s(db, "SELECT path, what, content FROM files ORDER BY rowid");
    while (s.step()) {
      const auto b = s.blob(2);
      files_.push_back({s.text(0), s.text(1), std::string(reinterpret_cast<const char*>(b.data()), b.size())});
    }
  }
  {
    sql::Statement s(db,
                     "SELECT d.id, d.role, d.kind, d.backend, d.board_backend, d.facts, count(r.seq), "
                     "coalesce(sum(length(r.args) + length(r.result)), 0), coalesce(sum(length(r.args) + r.raw_size), 0), "
                     "coalesce(sum(r.encoding <> 'raw'), 0), coalesce(sum(r.error_code IS NOT NULL), 0), "
                     "coalesce(min(r.t_ns), 0), coalesce(max(r.t_ns), 0) "
                     "FROM devices d LEFT JOIN records r ON r.device = d.id GROUP BY d.id ORDER BY d.id");
    while (s.step()) {
      LogDevice d;
      d.id = static_cast<int>(s.integer(0));
      d.role = s.text(1);
      d.kind = s.text(2);
      d.backend = s.text(3);
      d.board_backend = s.text(4);
      d.facts = s.text(5);
      d.records = static_cast<std::uint64_t>(s.integer(6));
      d.stored_bytes = static_cast<std::uint64_t>(s.integer(7));
      d.raw_bytes = static_cast<std::uint64_t>(s.integer(8));
      d.frames = static_cast<std::uint64_t>(s.integer(9));
      d.errors = static_cast<std::uint64_t>(s.integer(10));
      d.first_ns = s.integer(11);
      d.last_ns = s.integer(12);
      devices_.push_back(std::move(d));
    }
  }
}

LogFile::~LogFile() = default;

std::string LogFile::meta(const std::string& key) const {
  auto it = meta_.find(key);
  return it == meta_.end() ? std::string() : it->second;
}

namespace {
template <class T>
T parse_meta(const LogFile& log, const std::string& key, const char* expected) {
  const auto v = log.meta(key);
  if (v.empty()) return T{};
  T out{};
  const auto* end = v.data() + v.size();
  const auto [ptr, ec] = std::from_chars(v.data(), end, out);
  if (ec != std::errc() || ptr != end || (std::is_floating_point_v<T> && !std::isfinite(static_cast<double>(out)))) {
    throw LogError(log.path() + ": meta '" + key + "': expected " + expected + ", found '" + v + "'");
  }
  return out;
}
}  // namespace

std::int64_t LogFile::meta_integer(const std::string& key) const {
  return parse_meta<std::int64_t>(*this, key, "an integer");
}
std::uint64_t LogFile::meta_unsigned(const std::string& key) const {
  return parse_meta<std::uint64_t>(*this, key, "an unsigned integer");
}
double LogFile::meta_number(const std::string& key) const { return parse_meta<double>(*this, key, "a finite number"); }

std::int64_t LogFile::recorded_through_ns() const { return meta_integer("recorded_through_ns"); }

const LogDevice* LogFile::device(const std::string& role) const {
  for (const auto& d : devices_) {
    if (d.role == role) return &d;
  }
  return nullptr;
}

std::string describe_log(const LogFile& log) {
  std::ostringstream out;
  char buf[160];
  out << "log           " << log.path() << " (schema " << log.meta("schema_version") << ", recorded by touchline "
      << log.meta("touchline_version") << ")\n";
  out << "board         " << log.meta("board_name") << " (" << log.meta("board_file") << "), seed " << log.meta("seed")
      << ", " << log.meta("time_mode") << " time";
  if (log.meta("simulate") != "[]" && !log.meta("simulate").empty()) out << ", --sim " << log.meta("simulate");
  out << "\n";
  const double through = static_cast<double>(log.recorded_through_ns()) * 1e-9;
  if (log.complete()) {
    std::snprintf(buf, sizeof buf, "%.3f s played (%s ticks of %s us)", log.meta_number("played_s"),
                  log.meta("ticks").c_str(), log.meta("base_period_us").c_str());
    out << "duration      " << buf << ", recorded " << log.meta("started_utc") << "\n";
    out << "trace hash    " << log.meta("trace_hash") << "\n";
    if (log.meta("time_mode") == "real") {
      out << "real clock    " << log.meta("slips") << " slips, " << log.meta("overruns")
          << " overruns (with none, a replay gives the recorded trace hash)\n";
    }
    if (log.meta("dropped_records") != "0") {
      out << "dropped       " << log.meta("dropped_records") << " records (the queue was full on the real clock)\n";
    }
  } else {
    std::snprintf(buf, sizeof buf, "%.3f s", through);
    out << "duration      incomplete: the run did not finish (killed?); whole up to " << buf << " of the "
        << log.meta("duration_s") << " s asked, recorded " << log.meta("started_utc") << "\n";
  }
  out << "files        ";
  for (const auto& f : log.files()) out << " " << f.path << " (" << f.what << ", " << f.content.size() << " B)";
  out << "\n";
  std::snprintf(buf, sizeof buf, "%-14s %-15s %-10s %8s %10s %10s %10s  %s\n", "role", "kind", "backend", "records",
                "bytes", "from_s", "to_s", "frames");
  out << "devices\n  " << buf;
  std::uint64_t total = 0;
  for (const auto& d : log.devices()) {
    total += d.stored_bytes;
    std::string frames;
    if (d.frames > 0) {
      char f[96];
      std::snprintf(f, sizeof f, "%llu frames, %s raw, compression %.2f:1", static_cast<unsigned long long>(d.frames),
                    format_bytes(d.raw_bytes).c_str(),
                    d.stored_bytes > 0 ? static_cast<double>(d.raw_bytes) / static_cast<double>(d.stored_bytes) : 0.0);
      frames = f;
    }
    if (d.errors > 0) frames += (frames.empty() ? "" : ", ") + std::to_string(d.errors) + " errors";
    std::snprintf(buf, sizeof buf, "%-14s %-15s %-10s %8llu %10s %10.3f %10.3f  %s\n", d.role.c_str(), d.kind.c_str(),
                  d.backend.c_str(), static_cast<unsigned long long>(d.records), format_bytes(d.stored_bytes).c_str(),
                  static_cast<double>(d.first_ns) * 1e-9, static_cast<double>(d.last_ns) * 1e-9, frames.c_str());
    out << "  " << buf;
  }
  std::error_code ec;
  const auto size = std::filesystem::file_size(log.path(), ec);
  out << "total         " << format_bytes(total) << " of records in a file of " << format_bytes(ec ? 0 : size) << "\n";
  return out.str();
}

class RecordCursor::Impl {
 public:
  Impl(const std::string& path, int device)
      : device_id(device),
        db(path, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX),
        select(db, "SELECT seq, t_ns, call, args, error_code, error_message, result, encoding, raw_size "
                   "FROM records WHERE device = ? ORDER BY seq") {
    select.bind(1, static_cast<std::int64_t>(device));
  }
  int device_id;
  sql::Database db;
  sql::Statement select;
  std::optional<std::int64_t> last_seq;  // a damaged index can return rows out of order
};

RecordCursor::RecordCursor(const std::string& path, int device) : impl_(std::make_unique<Impl>(path, device)) {}
RecordCursor::~RecordCursor() = default;

bool RecordCursor::next(LogRecord& out) {
  auto& s = impl_->select;
  if (!s.step()) return false;
  out.seq = s.integer(0);
  if (impl_->last_seq && out.seq <= *impl_->last_seq) {
    throw LogError(impl_->db.path() + ": device " + std::to_string(impl_->device_id) + ": record " +
                   std::to_string(out.seq) + " comes after record " + std::to_string(*impl_->last_seq) +
                   ": expected records in rising sequence order (the log is damaged)");
  }
  impl_->last_seq = out.seq;
  out.t_ns = s.integer(1);
  out.call_number = s.integer(2);
  out.call = call_from_number(out.call_number);
  const auto args = s.blob(3);
  out.args.assign(args.begin(), args.end());
  out.error.reset();
  out.error_code.clear();
  out.error_message.clear();
  if (!s.is_null(4)) {
    out.error_code = s.text(4);
    out.error = error_code_from_string(out.error_code);
    out.error_message = s.text(5);
  }
  const auto stored = s.blob(6);
  const auto encoding = s.text(7);
  const std::int64_t raw_size_stored = s.integer(8);
  const auto how = encoding_from_name(encoding);
  if (!how) {
    throw LogError(impl_->db.path() + ": record " + std::to_string(out.seq) + " of device " +
                   std::to_string(impl_->device_id) + ": expected encoding 'raw', 'zlib' or 'deltaN+zlib', found '" +
                   encoding + "'");
  }
  if (!how->deflate) {
    out.result.assign(stored.begin(), stored.end());
    return true;
  }
  if (raw_size_stored < 0 || raw_size_stored > kMaxRawRecordBytes) {
    throw LogError(impl_->db.path() + ": record " + std::to_string(out.seq) + " of device " +
                   std::to_string(impl_->device_id) + ": expected a raw_size from 0 to " +
                   std::to_string(kMaxRawRecordBytes) + " bytes, found " + std::to_string(raw_size_stored));
  }
  const auto raw_size = static_cast<std::size_t>(raw_size_stored);
  out.result.resize(raw_size);
  uLongf size = static_cast<uLongf>(raw_size);
  const int rc = uncompress(reinterpret_cast<Bytef*>(out.result.data()), &size,
                            reinterpret_cast<const Bytef*>(stored.data()), static_cast<uLong>(stored.size()));
  if (rc != Z_OK || size != raw_size) {
    throw LogError(impl_->db.path() + ": record " + std::to_string(out.seq) + " of device " +
                   std::to_string(impl_->device_id) + ": its zlib result does not inflate to the " +
                   std::to_string(raw_size) + " bytes its raw_size says (zlib: " + zError(rc) + ")");
  }
  for (std::size_t i = how->delta; i < raw_size && how->delta != 0; ++i) {
    out.result[i] = static_cast<std::byte>(std::to_integer<unsigned>(out.result[i]) +
                                           std::to_integer<unsigned>(out.result[i - how->delta]));
  }
  return true;
}

std::string describe_args(Call call, std::span<const std::byte> args) {
  PayloadReader r(args);
  std::ostringstream out;
  const char* sep = "";
  switch (call) {
    case Call::set_wheel_speeds:
    case Call::head_command: {
      double v = 0.0;
      while (r.get(v)) {
        out << sep << v;
        sep = ", ";
      }
      break;
    }
    case Call::run_loops:
    case Call::acquire:
    case Call::read_state: {
      std::int64_t ns = 0;
      if (r.get(ns)) out << (call == Call::run_loops ? "at " : "timeout ") << static_cast<double>(ns) * 1e-9 << " s";
      break;
    }
    case Call::digital_read:
    case Call::read_edges: {
      std::uint32_t n = 0;
      if (r.get(n)) out << (call == Call::digital_read ? "channel " : "room for ") << n;
      break;
    }
    case Call::output_write: {
      bool b = false;
      if (r.get_bool(b)) out << (b ? "on" : "off");
      break;
    }
    default: break;
  }
  return out.str();
}

}  // namespace touchline::recording
