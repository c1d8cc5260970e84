// `touchline run` stopped by SIGTERM, as systemd stops touchline@.service: the robot
// stops safely (wheels to zero, the head holds) within 100 ms of the signal, and the
// program writes its summary and exits 0. Observed from outside, as a process: the
// device calls in the run's log (--record), each stamped on CLOCK_MONOTONIC through the
// log's t0, against the time the test sent the signal.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <time.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "temp_board.hpp"
#include "touchline/recording/log_file.hpp"
#include "touchline/recording/payload.hpp"

extern char** environ;

namespace {

namespace rec = touchline::recording;
using touchline::testing::TempBoardDir;
using namespace std::chrono_literals;

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// The child's pid; stdout and stderr go to files.
pid_t spawn(const std::vector<std::string>& args, const std::string& out, const std::string& err) {
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_addopen(&files, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&files, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&files, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &files, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&files);
  return rc == 0 ? pid : -1;
}

// The exit status, or nullopt when the child is still running after `limit` (then killed).
std::optional<int> wait_for(pid_t pid, std::chrono::milliseconds limit) {
  const auto until = std::chrono::steady_clock::now() + limit;
  int status = 0;
  while (std::chrono::steady_clock::now() < until) {
    if (waitpid(pid, &status, WNOHANG) == pid) return status;
    std::this_thread::sleep_for(1ms);
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return std::nullopt;
}

double ms(std::int64_t ns) { return static_cast<double>(ns) / 1e6; }

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

struct Call {
  std::int64_t t_ns = 0;  // relative to the log's t0
  rec::Call call{};
  std::vector<double> args;    // the doubles of the arguments (wheel speeds, a head command)
  std::vector<double> result;  // read_state: pan, tilt, ...
};

std::vector<double> doubles(const std::vector<std::byte>& bytes, std::size_t n) {
  std::vector<double> out(n);
  rec::PayloadReader r(bytes);
  for (auto& v : out) r.get(v);
  return out;
}

std::vector<Call> calls_of(const std::string& log, const rec::LogFile& file, const std::string& role) {
  const auto* device = file.device(role);
  if (device == nullptr) return {};
  rec::RecordCursor cursor(log, device->id);
  std::vector<Call> out;
  rec::LogRecord r;
  while (cursor.next(r)) {
    if (!r.call) continue;
    Call c{r.t_ns, *r.call, {}, {}};
    if (c.call == rec::Call::set_wheel_speeds) c.args = doubles(r.args, 4);
    if (c.call == rec::Call::head_command) c.args = doubles(r.args, 3);
    if (c.call == rec::Call::read_state && !r.error) c.result = doubles(r.result, 2);
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace

TEST(StopSignal, SigtermStopsTheWheelsWithin100msAndTheRunEndsWithItsSummary) {
  TempBoardDir dir;
  const auto log = (dir.path() / "run.tlog").string();
  const auto summary = (dir.path() / "summary.json").string();
  const pid_t pid = spawn({TOUCHLINE_BINARY, "run", "--board", std::string(TOUCHLINE_SOURCE_DIR) + "/boards/sim.toml",
                           "--realtime", "--duration", "60", "--record", log, "--summary", summary, "--quiet"},
                          (dir.path() / "stdout").string(), (dir.path() / "stderr").string());
  ASSERT_GT(pid, 0);

  // The run has begun when its log holds t0 (written as tick 0 is set); then a second of
  // driving, so that the wheels are turning when the signal comes.
  std::int64_t t0_ns = 0;
  for (int i = 0; i < 3000 && t0_ns == 0; ++i) {
    std::this_thread::sleep_for(10ms);
    try {
      const rec::LogFile file(log);
      if (const auto t0 = file.meta("t0_ns"); !t0.empty()) t0_ns = std::stoll(t0);
    } catch (const std::exception&) {
      // not created yet, or its header not yet committed
    }
  }
  ASSERT_NE(t0_ns, 0) << "the run did not start within 30 s: " << slurp(dir.path() / "stderr");
  std::this_thread::sleep_for(1s);

  const std::int64_t signalled_ns = monotonic_ns();
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  const auto status = wait_for(pid, 10s);
  const std::int64_t exited_ns = monotonic_ns();
  ASSERT_TRUE(status.has_value()) << "still running 10 s after SIGTERM";
  ASSERT_TRUE(WIFEXITED(*status)) << "ended by signal " << (WIFSIGNALED(*status) ? WTERMSIG(*status) : 0);
  EXPECT_EQ(WEXITSTATUS(*status), 0) << slurp(dir.path() / "stderr");
  // Writing the summary and closing the log take a little; systemd waits 90 s by default
  // (the unit sets TimeoutStopSec=5).
  EXPECT_LT(exited_ns - signalled_ns, 5'000'000'000) << "exit took " << ms(exited_ns - signalled_ns) << " ms";
  const auto err = slurp(dir.path() / "stderr");
  EXPECT_NE(err.find("touchline: stopped by SIGTERM"), std::string::npos) << err;

  // The summary says so, with the program's own measure of the stop.
  const auto s = nlohmann::json::parse(slurp(summary));
  const auto& ex = s.at("executive");
  EXPECT_EQ(s.at("time_mode"), "real");
  EXPECT_TRUE(ex.at("stopped_on_request").get<bool>());
  EXPECT_FALSE(ex.at("stopped_by_overrun").get<bool>());
  EXPECT_EQ(ex.at("stop_signal"), "SIGTERM");
  EXPECT_LT(ex.at("stop_latency_ms").get<double>(), 100.0);
  EXPECT_GT(s.at("duration_s").get<double>(), 0.9);
  EXPECT_LT(s.at("duration_s").get<double>(), 59.0);
  EXPECT_GT(s.at("match").at("distance_driven_m").get<double>(), 0.1);  // it was driving

  // The devices, as the log saw them.
  const rec::LogFile file(log);
  EXPECT_TRUE(file.complete());
  EXPECT_EQ(std::stoll(file.meta("t0_ns")), t0_ns);
  const auto drive = calls_of(log, file, "drive");
  std::optional<std::size_t> last_speeds;
  bool moved = false;
  for (std::size_t i = 0; i < drive.size(); ++i) {
    if (drive[i].call != rec::Call::set_wheel_speeds) continue;
    last_speeds = i;
    for (double v : drive[i].args) moved = moved || v != 0.0;
  }
  ASSERT_TRUE(last_speeds.has_value());
  EXPECT_TRUE(moved) << "the wheels never turned before the signal";
  const auto& zero = drive[*last_speeds];
  EXPECT_EQ(zero.args, (std::vector<double>{0.0, 0.0, 0.0, 0.0})) << "the last wheel command is not zero";
  // Stamped at the logical time of the tick that saw the request: its release, which the
  // signal may follow by less than a base period (5 ms) when it came while the tick thread
  // was waking up; and within 100 ms of the signal.
  const std::int64_t zero_after_signal_ns = t0_ns + zero.t_ns - signalled_ns;
  EXPECT_GT(zero_after_signal_ns, -5'000'000);
  EXPECT_LT(zero_after_signal_ns, 100'000'000) << ms(zero_after_signal_ns) << " ms after the signal";
  // Nothing after it but the drive's stop (sim.toml's wheels run a software PID: stopping
  // the drive is what sets the motors' duty to zero), at the real time it happened.
  ASSERT_EQ(drive.size(), *last_speeds + 2);
  EXPECT_EQ(drive.back().call, rec::Call::stop);
  EXPECT_GE(t0_ns + drive.back().t_ns, signalled_ns);
  EXPECT_LT(t0_ns + drive.back().t_ns - signalled_ns, 100'000'000)
      << "the drive stopped " << ms(t0_ns + drive.back().t_ns - signalled_ns) << " ms after the signal";

  std::printf("SIGTERM: wheels commanded to zero at %+.2f ms (the tick's release), the drive stopped at %+.2f ms, "
              "the program's own measure %.2f ms, exit at %.1f ms\n",
              ms(zero_after_signal_ns), ms(t0_ns + drive.back().t_ns - signalled_ns),
              ex.at("stop_latency_ms").get<double>(), ms(exited_ns - signalled_ns));

  // The head holds where it is: its last command is the angles it last read, at the same tick.
  const auto head = calls_of(log, file, "pan_tilt");
  std::optional<std::size_t> last_command;
  for (std::size_t i = 0; i < head.size(); ++i) {
    if (head[i].call == rec::Call::head_command) last_command = i;
  }
  ASSERT_TRUE(last_command.has_value());
  ASSERT_GE(*last_command, 1u);
  const auto& hold = head[*last_command];
  const auto& read = head[*last_command - 1];
  ASSERT_EQ(read.call, rec::Call::read_state);
  ASSERT_EQ(read.result.size(), 2u);
  EXPECT_EQ(hold.t_ns, zero.t_ns);
  EXPECT_EQ(read.t_ns, zero.t_ns);
  EXPECT_EQ(hold.args[0], read.result[0]);
  EXPECT_EQ(hold.args[1], read.result[1]);
}
