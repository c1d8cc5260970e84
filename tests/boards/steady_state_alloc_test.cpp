// After start-up, running ticks allocates no heap memory. This binary counts every
// operator new (support/heap_counter.cpp), runs the default board (every kind of task)
// and checks that 10,000 ticks in steady state allocate nothing.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include <set>
#include <string>

#include "heap_counter.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/robot.hpp"

namespace boards = touchline::boards;

// The default board runs every kind of task but the strategy, which drives in the motion
// task's place on the Ball Blaster's board, and the omni camera's, which only the ERSOW
// robot has: between them, the whole catalogue.
TEST(SteadyState, TheThreeBoardsRunEveryKindOfTask) {
  // Every task but the SanBot board's two: they call libraries that allocate on every frame
  // (OpenCV's findContours for the omni candidates, zxing-cpp's decoder for the codes), on
  // the cameras' own threads, and hand the control loop fixed-size percepts.
  std::set<std::string> names = {"omni_candidates", "front_camera"};
  for (const char* file : {"/boards/sim.toml", "/boards/sim-ballblaster.toml", "/boards/sim-ersow.toml"}) {
    for (const auto& t : boards::load_board(std::string(TOUCHLINE_SOURCE_DIR) + file).tasks) names.insert(t.name);
  }
  EXPECT_EQ(names.size(), boards::task_catalog().size());
}

namespace {
#ifdef TOUCHLINE_UNDER_SANITIZER
constexpr std::uint64_t kTicks = 1'000;  // rendering is slow under a sanitizer
#else
constexpr std::uint64_t kTicks = 10'000;
#endif

// `ticks` ticks of the board after 100 of start-up allocate nothing; the run's summary.
boards::RunSummary ticks_allocate_nothing(const std::string& file, std::uint64_t ticks) {
  const auto board = boards::load_board(std::string(TOUCHLINE_SOURCE_DIR) + file);
  boards::RunOptions options;
  options.seed = 3;
  boards::Robot robot(board, options);
  robot.start();
  EXPECT_TRUE(robot.run_ticks(100));  // past start-up: every task has run
  const std::uint64_t before = touchline::testing::heap_allocations();
  EXPECT_TRUE(robot.run_ticks(ticks));
  const std::uint64_t during = touchline::testing::heap_allocations() - before;
  EXPECT_EQ(during, 0u);
  auto summary = robot.finish(0.0);
  EXPECT_EQ(summary.ticks, 100 + ticks);
  return summary;
}

void ten_thousand_ticks_allocate_nothing(const std::string& file) { (void)ticks_allocate_nothing(file, kTicks); }
}  // namespace

TEST(SteadyState, TenThousandTicksAllocateNothing) { ten_thousand_ticks_allocate_nothing("/boards/sim.toml"); }

TEST(SteadyState, TenThousandTicksOfTheBallBlasterPlayingAllocateNothing) {
  ten_thousand_ticks_allocate_nothing("/boards/sim-ballblaster.toml");
}

// The SAURO board: the LEDs drawn as lights, the head toward them, the paper method's fixes
// made and scored at the stops.
TEST(SteadyState, TenThousandTicksOfSauroLocatingFromItsBeaconsAllocateNothing) {
  ten_thousand_ticks_allocate_nothing("/boards/sim-sauro.toml");
}

// The AVBSLS board: the head on the real Dynamixel driver over the bus emulator, the
// landmark search, pole bearings fused and the paper's pipeline beside the filter.
TEST(SteadyState, TheAvbslsRobotOnItsDynamixelHeadAllocatesNothing) {
  const auto summary = ticks_allocate_nothing("/boards/sim-avbsls.toml", kTicks);
  ASSERT_GE(summary.localization.methods.size(), 3u);
  EXPECT_EQ(summary.localization.methods[2].name, "avbsls");
#ifndef TOUCHLINE_UNDER_SANITIZER
  EXPECT_GT(summary.localization.methods[2].fixes, 10u);  // it did locate itself meanwhile
#endif
}

TEST(SteadyState, TheErsowRobotLocatingItselfFromItsOmniCameraAllocatesNothing) {
  // The omni camera task (its floor view and L-corner detector) and the ERSOW method fused,
  // from the start of the Table III route to its fourth stop (25 s).
  const auto summary = ticks_allocate_nothing("/boards/sim-ersow.toml", std::min<std::uint64_t>(kTicks, 5'000));
  ASSERT_EQ(summary.localization.methods.size(), 3u);
  EXPECT_EQ(summary.localization.methods[2].name, "ersow");
#ifndef TOUCHLINE_UNDER_SANITIZER
  EXPECT_GT(summary.localization.methods[2].fixes, 50u);  // it did locate itself meanwhile
#endif
}

TEST(SteadyState, KeepingTheTrackForAPlotAllocatesNothing) {
  // The track's room is reserved from the duration: sampling it every 0.1 s, and the
  // frames' sightings, take none in the ticks.
  const auto board = boards::load_board(std::string(TOUCHLINE_SOURCE_DIR) + "/boards/sim.toml");
  constexpr std::uint64_t kTrackTicks = 4'000;
  boards::RunOptions options;
  options.seed = 3;
  options.keep_track = true;
  options.duration_s = (100 + kTrackTicks) * 0.005;
  boards::Robot robot(board, options);
  robot.start();
  ASSERT_TRUE(robot.run_ticks(100));
  const std::uint64_t before = touchline::testing::heap_allocations();
  ASSERT_TRUE(robot.run_ticks(kTrackTicks));
  const std::uint64_t during = touchline::testing::heap_allocations() - before;
  EXPECT_EQ(during, 0u);
  const auto summary = robot.finish(0.0);
  EXPECT_GE(summary.track.t_s.size(), kTrackTicks / 20);  // a sample every 20 ticks
  EXPECT_FALSE(summary.track.sightings.empty());
  EXPECT_EQ(summary.track.samples_dropped, 0u);
}

TEST(SteadyState, ARouteWithStopsAllocatesNothingWhileStoppingTurningAndHolding) {
  const auto board = boards::load_board(std::string(TOUCHLINE_SOURCE_DIR) + "/boards/sim.toml");
  boards::RunOptions options;
  options.route = touchline::control::Route{
      {{-0.6, -0.35, std::nullopt, 0.0}, {0.0, -0.35, 1.5, 1.0}, {0.5, 0.0, std::nullopt, 0.5}, {0.0, 0.3, -3.0, 0.0}},
      true,
      "test"};
  boards::Robot robot(board, options);
  robot.start();
  ASSERT_TRUE(robot.run_ticks(100));
  const std::uint64_t before = touchline::testing::heap_allocations();
  ASSERT_TRUE(robot.run_ticks(6'000));  // 30 s: laps of the four waypoints, with their stops
  const std::uint64_t during = touchline::testing::heap_allocations() - before;
  EXPECT_EQ(during, 0u);
  const auto summary = robot.finish(0.0);
  EXPECT_GE(summary.route.stops_measured, 2u);  // it did stop, turn and hold meanwhile (a lap takes about 20 s)
}

TEST(SteadyState, OnTheRealClockWithAThreadedGroupTicksAllocateNothing) {
  // The same board on the real clock: localization runs in its own thread, released by a
  // semaphore; 200 ticks (one second) after a warm-up allocate nothing either.
  const auto board = boards::load_board(std::string(TOUCHLINE_SOURCE_DIR) + "/boards/sim.toml");
  boards::RunOptions options;
  options.realtime = true;
  boards::Robot robot(board, options);
  robot.start();
  ASSERT_TRUE(robot.run_ticks(40));
  const std::uint64_t before = touchline::testing::heap_allocations();
  ASSERT_TRUE(robot.run_ticks(200));
  const std::uint64_t during = touchline::testing::heap_allocations() - before;
  EXPECT_EQ(during, 0u);
  (void)robot.finish(0.0);
}

TEST(SteadyState, RecordingTicksAllocateNothing) {
  // --record: the recording devices copy each call into the recorder's queue; its writer
  // thread reuses its buffers (SQLite and zlib allocate with malloc, not counted here).
  const auto board = boards::load_board(std::string(TOUCHLINE_SOURCE_DIR) + "/boards/sim.toml");
  boards::RunOptions options;
  const auto log = std::filesystem::temp_directory_path() / ("touchline-steady-" + std::to_string(getpid()) + ".tlog");
  options.record_file = log.string();
  {
    boards::Robot robot(board, options);
    robot.start();
    ASSERT_TRUE(robot.run_ticks(100));
    const std::uint64_t before = touchline::testing::heap_allocations();
    ASSERT_TRUE(robot.run_ticks(2'000));
    const std::uint64_t during = touchline::testing::heap_allocations() - before;
    EXPECT_EQ(during, 0u);
    const auto summary = robot.finish(0.0);
    EXPECT_GT(summary.recording.records, 10'000u);
  }
  std::filesystem::remove(log);
}

TEST(SteadyState, TheCounterCountsAllocations) {
  // The check above means something only if this binary's operator new is the one used.
  const std::uint64_t before = touchline::testing::heap_allocations();
  int* volatile p = new int(7);  // volatile: the allocation cannot be elided
  delete p;
  EXPECT_EQ(touchline::testing::heap_allocations() - before, 1u);
}
