// The soak (issue #12, docs/reliability.md#the-soak): the Ball Blaster's match
// (boards/sim-ballblaster.toml) for an hour of robot time in virtual time, while five faults
// of three devices come again and again at random times drawn from the run's seed
// (fault_*_every_s: once in each period, mocks/fault_window.hpp). It checks that the run
// never stopped and kept its rate, that no estimate was ever NaN, that the heap did not
// grow after the first minute (measured each minute), and that the summary's health
// timeline has one episode for each fault episode the schedule says came.
//
// `make soak` runs the hour (TOUCHLINE_SOAK_S=3600; about 5 minutes here). make test runs
// the same for three minutes, the default, so that it cannot rot.

#include <gtest/gtest.h>
#include <malloc.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <unistd.h>
#include <vector>

#include "board_run.hpp"
#include "touchline/mocks/fault_window.hpp"

namespace boards = touchline::boards;
namespace mocks = touchline::mocks;
using touchline::testing::sample_board_text;
using touchline::testing::TempBoardDir;

namespace {

constexpr std::uint64_t kSeed = 7;

double soak_seconds() {
  const char* s = std::getenv("TOUCHLINE_SOAK_S");
  return s != nullptr ? std::atof(s) : 180.0;
}

// One repeating fault: its device, its keys' name, and its window (every_s apart, from at_s).
struct Fault {
  const char* role;
  const char* name;
  double at_s, for_s, every_s;
};
// Periods that share no common multiple below the hour, so that the faults meet each other
// in every combination: a stall during a servo's silence, a freeze during an overload.
const std::vector<Fault>& faults() {
  static const std::vector<Fault> f = {
      {"head_camera", "stall", 20.0, 2.0, 97.0},    {"head_camera", "disconnect", 50.0, 1.5, 173.0},
      {"compass", "freeze", 30.0, 2.0, 113.0},      {"pan_tilt", "silent", 10.0, 1.0, 71.0},
      {"pan_tilt", "overload", 40.0, 1.5, 131.0},
  };
  return f;
}

mocks::FaultWindow window(const Fault& f) {
  mocks::FaultWindow w{f.at_s, f.for_s, f.every_s, mocks::fault_seed(kSeed, f.role, f.name)};
  return w;
}

std::string board_with_faults() {
  std::string text = sample_board_text("sim-ballblaster.toml");
  for (const auto& f : faults()) {
    const auto table = text.find(std::string("[devices.") + f.role + "]");
    const std::string backend = "backend = \"sim\"\n";
    const auto line = text.find(backend, table);
    if (table == std::string::npos || line == std::string::npos) throw std::logic_error(f.role);
    char keys[200];
    std::snprintf(keys, sizeof keys, "fault_%s_at_s = %.1f\nfault_%s_for_s = %.1f\nfault_%s_every_s = %.1f\n", f.name,
                  f.at_s, f.name, f.for_s, f.name, f.every_s);
    text.insert(line + backend.size(), keys);
  }
  return text;
}

// A device's fault episodes that started before `until_s`: its faults' windows, merged
// when one starts before the last ends or within `settle_s` of its end (the device is not
// back to ok yet; the fault matrix measured at most 0.47 s).
std::vector<std::pair<double, double>> episodes(const std::string& role, double until_s, double settle_s) {
  std::vector<std::pair<double, double>> w;
  for (const auto& f : faults()) {
    if (role != f.role) continue;
    const auto fw = window(f);
    for (std::uint64_t n = 0; n < fw.started_by(until_s); ++n) w.emplace_back(fw.start_of(n), fw.start_of(n) + f.for_s);
  }
  std::sort(w.begin(), w.end());
  std::vector<std::pair<double, double>> merged;
  for (const auto& x : w) {
    if (!merged.empty() && x.first <= merged.back().second + settle_s) {
      merged.back().second = std::max(merged.back().second, x.second);
    } else {
      merged.push_back(x);
    }
  }
  return merged;
}

std::size_t heap_in_use() { return mallinfo2().uordblks; }
std::size_t resident_bytes() {
  std::ifstream statm("/proc/self/statm");
  std::size_t pages = 0, resident = 0;
  statm >> pages >> resident;
  return resident * static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
}

bool finite(const touchline::localization::PoseEstimate& e) {
  if (!std::isfinite(e.pose.x_m) || !std::isfinite(e.pose.y_m) || !std::isfinite(e.pose.theta_rad)) return false;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (!std::isfinite(e.cov(i, j))) return false;
    }
  }
  return true;
}

TEST(Soak, AnHourOfRandomFaultsNoCrashNoNaNNoGrowthAndEveryFaultCounted) {
  const double duration = soak_seconds();
  ASSERT_GE(duration, 120.0) << "TOUCHLINE_SOAK_S: the heap is compared after the first minute";
  TempBoardDir dir;
  const auto board = boards::load_board(dir.write("board.toml", board_with_faults()));
  boards::RunOptions o;
  o.duration_s = duration;
  o.seed = kSeed;
  boards::Robot robot(board, o);
  robot.start();
  const std::uint64_t per_second = robot.ticks_for(1.0);
  const auto minutes = static_cast<int>(duration / 60.0);
  std::size_t heap_at_minute_one = 0, heap_peak_after = 0, rss_at_minute_one = 0, rss_peak_after = 0;
  std::uint64_t estimates = 0, not_finite = 0;
  for (int second = 1; second <= static_cast<int>(duration); ++second) {
    ASSERT_TRUE(robot.run_ticks(per_second)) << "stopped by an overrun at " << second << " s";
    if (const auto e = robot.estimate()) {
      ++estimates;
      if (!finite(*e)) ++not_finite;
    }
    if (second % 60 != 0) continue;
    const std::size_t heap = heap_in_use(), rss = resident_bytes();
    if (second == 60) {
      heap_at_minute_one = heap;
      rss_at_minute_one = rss;
    } else {
      heap_peak_after = std::max(heap_peak_after, heap);
      rss_peak_after = std::max(rss_peak_after, rss);
    }
    const int done = second / 60, bar = 30 * done / std::max(1, minutes);
    std::fprintf(stderr, "\r[%-30s] %3d/%d min  heap %.2f MiB  resident %.1f MiB", std::string(static_cast<std::size_t>(bar), '#').c_str(),
                 done, minutes, static_cast<double>(heap) / 1048576.0, static_cast<double>(rss) / 1048576.0);
  }
  std::fprintf(stderr, "\n");
  const auto s = robot.finish(0.0);

  // It ran to the end at its rate, and no estimate was ever NaN.
  EXPECT_EQ(s.ticks, robot.ticks_for(duration));
  EXPECT_EQ(s.overruns, 0u);
  EXPECT_EQ(estimates, static_cast<std::uint64_t>(duration));
  EXPECT_EQ(not_finite, 0u);
  EXPECT_TRUE(std::isfinite(s.localization.position_rmse_m));
  // The heap in use after the first minute: never above the first minute's by more than
  // the allocator's own noise (a few blocks).
  const double heap_growth = static_cast<double>(heap_peak_after) - static_cast<double>(heap_at_minute_one);
  const double rss_growth = static_cast<double>(rss_peak_after) - static_cast<double>(rss_at_minute_one);
  std::printf("heap in use at 1 min %.3f MiB, at most %+.1f KiB after; resident %.1f MiB, at most %+.1f KiB after\n",
              static_cast<double>(heap_at_minute_one) / 1048576.0, heap_growth / 1024.0,
              static_cast<double>(rss_at_minute_one) / 1048576.0, rss_growth / 1024.0);
  EXPECT_LE(heap_growth, 64.0 * 1024.0);
  EXPECT_LE(rss_growth, 1024.0 * 1024.0);

  // Each fault episode the schedule says came is one episode of the device's health, and
  // no other: the timeline lost nothing, and nothing failed that no fault explains.
  EXPECT_EQ(s.health_events_dropped, 0u);
  constexpr double kShownWithin = 0.8;  // the fault matrix's bound (the compass after its 0.5 s of staleness)
  for (const char* role : {"head_camera", "compass", "pan_tilt"}) {
    const auto expected = episodes(role, duration, 1.0);
    std::vector<double> starts;
    for (const auto& e : s.health_events) {
      if (e.role == role && e.from == "ok") starts.push_back(e.t_s);
    }
    // In order, each health episode starts within kShownWithin of the next fault episode's
    // start; a fault episode in the last second may not have shown yet.
    std::size_t matched = 0, next = 0;
    for (const double t : starts) {
      while (next < expected.size() && t > expected[next].first + kShownWithin) {
        EXPECT_GE(expected[next].first, duration - 1.0) << role << ": the fault at " << expected[next].first << " s never showed";
        ++next;
      }
      ASSERT_LT(next, expected.size()) << role << ": a health episode at " << t << " s that no fault explains";
      EXPECT_GE(t, expected[next].first - 1e-6) << role << ": a health episode at " << t << " s before its fault";
      ++matched;
      ++next;
    }
    std::size_t due = 0;
    for (const auto& ep : expected) due += ep.first < duration - 1.0 ? 1 : 0;
    std::printf("%-12s %zu fault episodes (%zu due to show), %zu health episodes, each within %.1f s of its fault\n", role,
                expected.size(), due, matched, kShownWithin);
    EXPECT_GE(matched, due) << role;
    EXPECT_GT(due, static_cast<std::size_t>(duration / 300.0)) << role << ": the soak injected too little";
  }
  for (const auto& d : s.devices) {
    if (d.role == "head_camera" || d.role == "compass" || d.role == "pan_tilt") {
      EXPECT_GT(d.errors + d.timeouts, 0u) << d.role;
    }
  }
}

}  // namespace
