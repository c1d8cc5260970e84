// Tests on the real clock: timing that a loaded machine can disturb. This binary runs
// alone (RUN_SERIAL), never beside other tests, so that they do not starve each other.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "touchline/boards/board.hpp"
#include "touchline/boards/robot.hpp"
#include "touchline/drivers/monotonic_clock.hpp"
#include "touchline/executive/executive.hpp"
#include "touchline/executive/logical_clock.hpp"
#include "touchline/executive/virtual_clock.hpp"

namespace ex = touchline::executive;
namespace hal = touchline::hal;
namespace boards = touchline::boards;
using namespace std::chrono_literals;

namespace {
boards::Board default_board() { return boards::load_board(std::string(TOUCHLINE_SOURCE_DIR) + "/boards/sim.toml"); }
boards::RunSummary run(const boards::Board& board, std::uint64_t seed, double seconds) {
  boards::RunOptions o;
  o.duration_s = seconds;
  o.seed = seed;
  return boards::run_robot(board, o);
}
}  // namespace

namespace {
// A fast task every 2 ms and a slow one every 16 ms that computes for 6 ms; the slow one
// reads the fast one's output and the fast one reads the slow one's.
struct TwoRateRig {
  hal::Clock& clock;
  ex::Executive exec;
  ex::Writer<std::uint64_t> fast_out, slow_out;
  ex::Reader<std::uint64_t> fast_in, slow_in;
  std::vector<hal::Timestamp> fast_wakes;

  TwoRateRig(hal::Clock& c, bool busy) : clock(c), exec({2ms}, c) {
    auto& a = exec.channel<std::uint64_t>("fast_count");
    auto& b = exec.channel<std::uint64_t>("slow_sum");
    fast_wakes.reserve(1000);
    const auto fast = exec.add_task({"fast", 1, 0}, [this](const ex::TickContext& t) {
      fast_wakes.push_back(clock.now());
      fast_out.write(t.tick + slow_in.read().value, t.release);
    });
    ex::TaskConfig slow_cfg{"slow", 8, 3};
    slow_cfg.thread = ex::ThreadPlacement::own;
    const auto slow = exec.add_task(slow_cfg, [this, busy](const ex::TickContext& t) {
      const auto v = fast_in.read().value;
      if (busy) {  // burn 6 ms of CPU: three fast periods
        const auto until = std::chrono::steady_clock::now() + 6ms;
        while (std::chrono::steady_clock::now() < until) {
        }
      }
      slow_out.write(v * 3 + 1, t.release);
    });
    fast_out = exec.writes(fast, a);
    fast_in = exec.reads(slow, a);
    slow_out = exec.writes(slow, b);
    slow_in = exec.reads(fast, b);
    exec.load();
  }
};
}  // namespace

TEST(Executive, OnTheRealClockTheFastGroupKeepsItsPeriodWhileASlowOneComputesInItsThread) {
  // The machine is shared: try up to ten times, spread over a few seconds so that a burst
  // of load elsewhere passes, for a run without a slip or an overrun, and compare that
  // run's data flow with the virtual one.
  ex::VirtualClock virtual_clock;
  TwoRateRig reference(virtual_clock, false);
  ASSERT_TRUE(reference.exec.run_ticks(200));
  bool clean = false;
  for (int attempt = 0; attempt < 10 && !clean; ++attempt) {
    if (attempt > 0) std::this_thread::sleep_for(200ms);
    touchline::drivers::MonotonicClock real;
    TwoRateRig rig(real, true);
    ASSERT_TRUE(rig.exec.run_ticks(200));
    rig.exec.shutdown();
    // Every release of either group either ran or was skipped (by a slip or an overrun).
    EXPECT_EQ(rig.exec.task_stats(1).releases + rig.exec.task_stats(1).skipped_releases, 25u);
    EXPECT_EQ(rig.exec.task_stats(0).releases + rig.exec.task_stats(0).skipped_releases, 200u);
    clean = rig.exec.slips() == 0 && rig.exec.overruns() == 0;
    if (clean) {
      // The fast group ran every tick, on time, although each slow execution spans three of
      // its periods: its median wake-up is well within a period.
      EXPECT_EQ(rig.exec.task_stats(0).releases, 200u);
      EXPECT_LT(rig.exec.wakeup_latency().percentile_us(0.5), 1000.0);
      EXPECT_EQ(rig.exec.task_stats(1).releases, 25u);
      EXPECT_EQ(rig.exec.trace_hex(), reference.exec.trace_hex());
      EXPECT_GE(rig.exec.task_stats(1).exec_ns_max, 6'000'000);
    }
  }
#ifndef TOUCHLINE_UNDER_SANITIZER
  // (Under a sanitizer the code runs several times slower: the threads are still checked
  // for races, but a clean real-time run is not required.)
  EXPECT_TRUE(clean) << "no run of ten was free of slips and overruns";
#endif
}

TEST(Executive, OnTheRealClockASlowGroupThatOverrunsIsSkippedNotWaitedFor) {
  touchline::drivers::MonotonicClock real;
  ex::Executive exec({2ms}, real);
  std::atomic<int> slow_runs{0};
  int fast_runs = 0;
  exec.add_task({"fast", 1, 0}, [&](const ex::TickContext&) { ++fast_runs; });
  ex::TaskConfig slow{"slow", 4, 0};  // 8 ms period
  slow.thread = ex::ThreadPlacement::own;
  exec.add_task(slow, [&](const ex::TickContext&) {
    ++slow_runs;
    std::this_thread::sleep_for(12ms);  // misses every deadline
  });
  exec.load();
  ASSERT_TRUE(exec.run_ticks(40));  // 80 ms
  exec.shutdown();
  EXPECT_GE(fast_runs + static_cast<int>(exec.slips()), 40);
  EXPECT_GE(exec.task_stats(1).overruns, 3u);
  EXPECT_GE(exec.task_stats(1).skipped_releases, 3u);
  EXPECT_LE(slow_runs.load(), 6);  // at most every other release of 10
}

TEST(Executive, TheLogicalClockReadsTheReleaseOfTheGroupThatRuns) {
  touchline::drivers::MonotonicClock real;
  ex::LogicalClock logical(real);
  ex::Executive exec({2ms}, real);
  std::vector<std::int64_t> offsets;  // logical now - release, seen from the worker
  ex::TaskConfig slow{"slow", 2, 1};
  slow.thread = ex::ThreadPlacement::own;
  exec.add_task(slow, [&](const ex::TickContext& t) { offsets.push_back((logical.now() - t.release).count()); });
  exec.add_task({"fast", 1, 0}, [](const ex::TickContext&) {});
  exec.load();
  ASSERT_TRUE(exec.run_ticks(10));
  exec.shutdown();
  EXPECT_EQ(offsets, std::vector<std::int64_t>(offsets.size(), 0));
  EXPECT_FALSE(offsets.empty());
}
TEST(Run, OnTheRealClockTheDataFlowIsTheVirtualOne) {
  // sim.toml runs localization in a thread of its own on the real clock. With no slip and
  // no overrun, LET and the logical clock make the run's trace equal the virtual one's.
  const auto board = default_board();
  const auto virtual_run = run(board, 9, 1.0);
  bool clean = false;
  for (int attempt = 0; attempt < 5 && !clean; ++attempt) {
    boards::RunOptions o;
    o.duration_s = 1.0;
    o.seed = 9;
    o.realtime = true;
    const auto real_run = boards::run_robot(board, o);
    EXPECT_EQ(real_run.time_mode, "real");
    EXPECT_GT(real_run.wakeup_latency.samples, 0u);
    clean = real_run.slips == 0 && real_run.overruns == 0;
    if (clean) {
      EXPECT_EQ(real_run.trace_hash, virtual_run.trace_hash);
      EXPECT_EQ(real_run.localization.position_rmse_m, virtual_run.localization.position_rmse_m);
    }
  }
#ifndef TOUCHLINE_UNDER_SANITIZER
  // (Under a sanitizer the code runs several times slower: the threads are still checked
  // for races, but a clean real-time run is not required.)
  EXPECT_TRUE(clean) << "no run of ten was free of slips and overruns";
#endif
}

TEST(Run, RealTimePacesTheScheduleOnTheClock) {
  boards::RunOptions o;
  o.duration_s = 0.2;
  o.realtime = true;
  const auto begin = std::chrono::steady_clock::now();
  const auto s = boards::run_robot(default_board(), o);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  EXPECT_EQ(s.time_mode, "real");
  EXPECT_GE(wall, 0.195);
  EXPECT_EQ(s.ticks, 40u);
}
