// --record and `touchline replay`: what a log must hold for a replay to need nothing
// else (the board's text, its field's, every file it names beside it), and a replay
// built back from it.

#include "recorded_run.hpp"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "touchline/recording/log_file.hpp"
#include "touchline/recording/recording_devices.hpp"
#include "touchline/recording/replay_devices.hpp"
#include "touchline/version.hpp"

namespace touchline::boards {

namespace fs = std::filesystem;

namespace {

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  if (!in && !in.eof()) throw RunError("--record: cannot read " + file.string() + " to store it in the log");
  return out.str();
}

// Every string value of the board (and every string of a list) that names a file
// beside the board: a colour table, calibration tables, a BPN's weights.
void named_files(const ParamSet& params, const fs::path& dir, std::set<std::string>& out) {
  const auto consider = [&](const std::string& value) {
    if (value.empty() || value.find('\n') != std::string::npos) return;
    std::error_code ec;
    if (fs::is_regular_file(dir / value, ec)) out.insert(fs::path(value).lexically_normal().string());
  };
  for (const auto& [key, entry] : params.entries()) {
    if (const auto* s = std::get_if<std::string>(&entry.value)) consider(*s);
    if (const auto* list = std::get_if<std::vector<std::string>>(&entry.value)) {
      for (const auto& s : *list) consider(s);
    }
  }
}

// A directory of its own for the stored files, removed when the replay is done.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "touchline-replay-XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) throw RunError("replay: cannot make a temporary directory for the log's files");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// A route (--path) as the log keeps it: every number exact.
std::string route_json(const control::Route& route) {
  nlohmann::json waypoints = nlohmann::json::array();
  for (const auto& w : route.waypoints) {
    nlohmann::json j = {{"x_m", w.x_m}, {"y_m", w.y_m}, {"stop_s", w.stop_s}};
    if (w.heading_rad) j["heading_rad"] = *w.heading_rad;
    waypoints.push_back(j);
  }
  return nlohmann::json{{"waypoints", waypoints}, {"loop", route.loop}, {"source", route.source}}.dump();
}

control::Route route_from(const std::string& log_file, const std::string& text) {
  try {
    const auto j = nlohmann::json::parse(text);
    control::Route route;
    for (const auto& w : j.at("waypoints")) {
      control::Waypoint p;
      p.x_m = w.at("x_m").get<double>();
      p.y_m = w.at("y_m").get<double>();
      p.stop_s = w.at("stop_s").get<double>();
      if (w.contains("heading_rad")) p.heading_rad = w["heading_rad"].get<double>();
      route.waypoints.push_back(p);
    }
    route.loop = j.at("loop").get<bool>();
    route.source = j.at("source").get<std::string>();
    return route;
  } catch (const nlohmann::json::exception& e) {
    throw recording::LogError(log_file + ": meta 'route': expected the JSON route of --path (waypoints, loop, "
                              "source), found '" + text + "' (" + e.what() + ")");
  }
}

}  // namespace

std::unique_ptr<recording::Recorder> open_recorder(const Board& board, const RunOptions& options, bool virtual_time) {
  recording::LogHeader h;
  h.touchline_version = kVersion;
  h.board_file = board.file;
  h.board_name = board.name;
  for (const auto& [role, spec] : board.devices) {
    if (spec.backend != spec.board_backend) h.simulate.push_back(role);
  }
  h.seed = options.seed;
  h.base_period_us = board.base_period_us;
  h.duration_s = options.duration_s;
  h.virtual_time = virtual_time;
  if (options.route) h.route = route_json(*options.route);
  const fs::path board_path(board.file);
  const fs::path dir = board_path.parent_path();
  h.files.push_back({board_path.filename().string(), "board", read_text(board_path)});
  std::set<std::string> beside;
  if (!board.field.file.empty()) {
    const auto field = fs::path(board.field.file).lexically_relative(dir.empty() ? fs::path(".") : dir);
    h.files.push_back({field.lexically_normal().string(), "field", read_text(board.field.file)});
    beside.insert(h.files.back().path);
  }
  std::set<std::string> named;
  for (const ParamSet* p : {&board.localization, &board.motion, &board.vision, &board.world, &board.run}) {
    named_files(*p, dir, named);
  }
  for (const auto& [role, spec] : board.devices) {
    named_files(spec.role_params, dir, named);
    named_files(spec.backend_params, dir, named);
  }
  for (const auto& file : named) {
    if (beside.count(file) == 0 && file != h.files.front().path) h.files.push_back({file, "beside", read_text(dir / file)});
  }
  try {
    return std::make_unique<recording::Recorder>(options.record_file, h, virtual_time);
  } catch (const recording::LogError& e) {
    throw RunError(std::string("--record: ") + e.what());
  }
}

std::unique_ptr<hal::Device> record_device(recording::Recorder& recorder, const DeviceSpec& spec,
                                           std::unique_ptr<hal::Device> device, const hal::Clock& clock) {
  const int id = recorder.add_device(spec.role, hal::to_string(spec.kind), spec.backend, spec.board_backend);
  return recording::record_device(std::move(device), recorder, id, clock);
}

hal::Device* recorded_backend(hal::Device* device) { return recording::recorded_device(device); }

std::unique_ptr<hal::Device> replay_device(recording::ReplaySession& session, const std::string& role,
                                           const hal::Clock& clock) {
  try {
    return session.make_device(role, clock);
  } catch (const recording::LogError& e) {
    throw RunError(std::string("replay: ") + e.what());
  }
}

void begin_recording_or_replay(recording::Recorder* recorder, recording::ReplaySession* replay, hal::Timestamp t0) {
  if (recorder != nullptr) recorder->begin(t0);
  if (replay != nullptr) replay->begin(t0);
}

void finish_recording(recording::Recorder& recorder, RunSummary& summary) {
  try {
    recorder.finish({summary.ticks, summary.duration_s, summary.trace_hash, summary.wall_time_s, summary.slips,
                     summary.overruns, summary.stopped_on_request, summary.stop_signal});
  } catch (const recording::LogError& e) {
    throw RunError(std::string("--record: ") + e.what());
  }
  const auto st = recorder.stats();
  RecordingReport& r = summary.recording;
  r.enabled = true;
  r.file = recorder.path();
  r.records = st.records;
  r.stored_bytes = st.stored_bytes;
  r.frames = st.frames;
  r.frame_raw_bytes = st.frame_raw_bytes;
  r.frame_stored_bytes = st.frame_stored_bytes;
  r.dropped = st.dropped;
  r.waits = st.waits;
}

namespace {

// A run that a stop request (SIGTERM) ended before tick `ticks`: the replay plays those
// ticks, then makes the same request, so that the safe stop's calls to the devices and
// their stop come at the recorded times.
RunSummary replay_stopped_on_request(const Board& board, RunOptions run, std::uint64_t ticks, int signal) {
  executive::StopRequest request;
  run.stop_request = &request;
  Robot robot(board, run);
  robot.start();
  const auto wall_begin = std::chrono::steady_clock::now();
  if (robot.run_ticks(ticks)) {
    request.request(signal);
    (void)robot.run_ticks(1);
  }
  if (run.progress) run.progress(1.0);
  return robot.finish(std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_begin).count());
}

}  // namespace

RunSummary replay_robot(const std::string& log_file, const ReplayOptions& options) {
  const recording::LogFile log(log_file);
  const auto& files = log.files();
  if (files.empty() || files.front().what != "board") {
    throw recording::LogError(log_file + ": expected the board file's text in table 'files', found none");
  }
  // The stored files where the board expects them: a field named "../x.toml" needs the
  // board one directory down.
  TempDir tmp;
  std::size_t up = 0;
  for (const auto& f : files) {
    std::size_t n = 0;
    for (const auto& part : fs::path(f.path)) {
      if (part != "..") break;
      ++n;
    }
    up = std::max(up, n);
  }
  fs::path dir = tmp.path();
  for (std::size_t i = 0; i < up; ++i) dir /= "d";
  for (const auto& f : files) {
    const fs::path at = (dir / f.path).lexically_normal();
    fs::create_directories(at.parent_path());
    std::ofstream out(at, std::ios::binary);
    out << f.content;
    if (!out) throw RunError("replay: cannot write " + at.string());
  }
  LoadOptions load;
  try {
    load.simulate = nlohmann::json::parse(log.meta("simulate")).get<std::vector<std::string>>();
  } catch (const nlohmann::json::exception&) {
    throw recording::LogError(log_file + ": meta 'simulate': expected a JSON list of roles, found '" +
                              log.meta("simulate") + "'");
  }
  const Board board = load_board(dir / files.front().path, load);

  recording::ReplaySession session(log);
  RunOptions run;
  run.seed = log.meta_unsigned("seed");
  run.replay = &session;
  run.progress = options.progress;
  if (const auto route = log.meta("route"); !route.empty()) run.route = route_from(log_file, route);
  const auto period_ns = board.base_period_us * 1000;
  // A whole log: the ticks it played. A killed run's: the ticks its records cover.
  // A run that failed to start has no tick: its start is replayed (one tick asked), and
  // fails again as it did.
  const std::int64_t ticks = std::max<std::int64_t>(
      1, log.complete() ? log.meta_integer("ticks") : log.recorded_through_ns() / period_ns);
  run.duration_s = static_cast<double>(ticks) * static_cast<double>(board.base_period_us) * 1e-6;
  RunSummary s = log.complete() && log.meta("stopped_on_request") == "1"
                     ? replay_stopped_on_request(board, run, static_cast<std::uint64_t>(ticks),
                                                 static_cast<int>(log.meta_integer("stop_signal")))
                     : run_robot(board, run);
  s.board = log.meta("board_file");
  ReplayReport& r = s.replay;
  r.enabled = true;
  r.log = log_file;
  r.log_complete = log.complete();
  r.recorded_trace_hash = log.meta("trace_hash");
  r.trace_hash_matches = log.complete() && r.recorded_trace_hash == s.trace_hash;
  if (auto d = session.divergence()) r.divergence = *d;
  return s;
}

}  // namespace touchline::boards
