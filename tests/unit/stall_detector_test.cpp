// The stall detector: a robot whose wheels drive on while its sonar's view does not come
// nearer is held; one that moves, at any angle to the wall, is not; windows it cannot
// judge (turning, no echo, a beam that jumps between objects, too little travel) are not
// judged; no allocation.

#include "touchline/behaviour/stall_detector.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>

#include "heap_counter.hpp"

namespace behaviour = touchline::behaviour;
namespace hal = touchline::hal;

namespace {
constexpr double kCycle = 0.02;  // the strategy's 50 Hz
constexpr double kNoEcho = std::numeric_limits<double>::infinity();
hal::Timestamp at(double s) { return hal::Timestamp::from_seconds(s); }

// The Ball Blaster field, its sonar on the rim with a 30-degree cone.
behaviour::StallDetectorConfig on_field() {
  behaviour::StallDetectorConfig c;
  behaviour::set_rectangle_walls(c, 1.83, 1.22);
  c.sonar_forward_m = 0.1;
  c.sonar_half_fov_rad = 15.0 * std::numbers::pi / 180.0;
  return c;
}

// Drives at `speed` from `from` along its heading for `cycles` from the cycle `first`;
// range(k, travel) is the sonar's reading. The wheels' pose and the believed one are the
// same here. Returns the cycle of the first stall found, or -1.
template <class Range>
int drive(behaviour::StallDetector& d, int first, int cycles, double speed, hal::Pose2 from, Range range) {
  for (int k = first; k < first + cycles; ++k) {
    const double travel = speed * kCycle * (k - first);
    const hal::Pose2 pose{from.x_m + travel * std::cos(from.theta_rad), from.y_m + travel * std::sin(from.theta_rad),
                          from.theta_rad};
    if (d.update(at(k * kCycle), pose, pose, range(k, travel))) return k;
  }
  return -1;
}
const hal::Pose2 kMidfield{-0.5, 0.0, 0.0};  // facing the far end wall squarely
}  // namespace

// The sonar's echo off the field's walls from `pose`, with the board's 1 cm of noise.
double echo(const behaviour::StallDetector& d, const hal::Pose2& pose, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, 0.01);
  return d.expected_echo(pose).range_m + noise(rng);
}

TEST(StallDetector, ARobotThatMovesIsNotStalledWhateverTheAngleOfTheWallItDrivesAt) {
  std::mt19937 rng(7);
  // From the middle towards the end wall, a corner, the side wall: the nearest echo passes
  // from the axis to an edge and from one wall to the next on the way.
  for (double heading_deg : {0.0, 20.0, 35.0, 60.0, 90.0, 150.0}) {
    behaviour::StallDetector d(on_field());
    const hal::Pose2 from{-0.3, -0.2, heading_deg * std::numbers::pi / 180.0};
    const int stall = drive(d, 0, 60, 0.3, from, [&](int k, double travel) {
      (void)k;
      return echo(d, {from.x_m + travel * std::cos(from.theta_rad), from.y_m + travel * std::sin(from.theta_rad),
                      from.theta_rad}, rng);
    });
    EXPECT_EQ(stall, -1) << heading_deg << " degrees";
    EXPECT_EQ(d.stalls(), 0u);
  }
}

TEST(StallDetector, WheelsThatTurnWhileTheWallBehindAnOpponentStaysPutAreAStallWithinTheWindow) {
  std::mt19937 rng(3);
  behaviour::StallDetector d(on_field());  // a 0.5 s window
  // Moving for a second, then held from cycle 50 while the wheels (and the pose the robot
  // believes) go on: the echo stays that of the pose where it was held.
  const auto moving = [&](int, double travel) { return echo(d, {kMidfield.x_m + travel, 0.0, 0.0}, rng); };
  const int free_run = drive(d, 0, 50, 0.3, kMidfield, moving);
  ASSERT_EQ(free_run, -1);
  const hal::Pose2 held{kMidfield.x_m + 0.3 * kCycle * 49, 0.0, 0.0};
  const hal::Pose2 believed{held.x_m + 0.3 * kCycle, 0.0, 0.0};  // drive() starts its travel from here
  const auto stays = [&](int, double) { return echo(d, held, rng); };
  const int stall = drive(d, 50, 100, 0.3, believed, stays);
  ASSERT_GE(stall, 50);
  // The window is the last 10 cm of the wheels' travel: 17 cycles at 0.3 m/s. Found once
  // it holds more held samples than moving ones, and within one window of the hold.
  EXPECT_LE(stall, 50 + 17);
  EXPECT_EQ(d.stalls(), 1u);
  const auto& s = d.last();
  EXPECT_EQ(s.number, 1u);
  EXPECT_EQ(s.to, at(stall * kCycle));
  EXPECT_NEAR(hal::to_seconds(s.to - s.from), 0.34, 1e-9);
  EXPECT_NEAR(s.wheel_travel_m, 0.3 * 0.34, 1e-9);
  // The samples are cleared: the next stall takes a window of its own.
  const int again = drive(d, stall + 1, 100, 0.3, believed, stays);
  EXPECT_GE(again, stall + 1 + 16);
  EXPECT_EQ(d.stalls(), 2u);
}

TEST(StallDetector, AnOpponentAgainstTheFrontReadsTooNearAndIsAStallWhateverTheSonarFaces) {
  for (const auto& config : {on_field(), behaviour::StallDetectorConfig{}}) {
    behaviour::StallDetector d(config);
    // Along a side wall, where a far echo would not be judged (below).
    const int stall = drive(d, 0, 50, 0.3, {-0.5, 0.45, 0.0}, [](int, double) { return behaviour::StallDetector::kTooNear; });
    EXPECT_EQ(stall, 17);  // the first cycle 10 cm of travel from the start (6 mm a cycle)
  }
}

// Driving along a side wall, the cone's edge meets it at a grazing angle: that echo, the
// nearest, hardly comes nearer however fast the robot drives. Not a stall, not judged.
TEST(StallDetector, AnEchoThatShouldNotComeNearerIsNotJudged) {
  behaviour::StallDetector d(on_field());
  EXPECT_NEAR(d.expected_echo(kMidfield).rate, 1.0, 1e-12);  // the axis, on the end wall
  EXPECT_NEAR(d.expected_echo(kMidfield).range_m, 0.915 + 0.5 - 0.1, 1e-12);
  const hal::Pose2 along{-0.5, 0.45, 0.0};
  // The edge's echo off the side wall, (0.61 - 0.45) / sin(15 degrees) away, the same all the way.
  const double edge = 0.16 / std::sin(15.0 * std::numbers::pi / 180.0);
  EXPECT_NEAR(d.expected_echo(along).range_m, edge, 1e-12);
  EXPECT_NEAR(d.expected_echo(along).rate, 0.0, 1e-12);
  EXPECT_EQ(drive(d, 0, 100, 0.3, along, [&](int, double) { return edge; }), -1);  // 30 cm, the end wall still farther
  // Without the field's walls only "too near" is judged.
  behaviour::StallDetector blind;
  EXPECT_EQ(drive(blind, 0, 200, 0.3, kMidfield, [](int, double) { return 0.8; }), -1);
}

TEST(StallDetector, WindowsItCannotJudgeAreNotJudged) {
  const auto held = [](int, double) { return 0.8; };
  {  // turning: the beam sweeps, a constant range says nothing
    behaviour::StallDetector d(on_field());
    for (int k = 0; k < 100; ++k) {
      const hal::Pose2 pose{-0.5 + 0.3 * kCycle * k, 0.0, 0.02 * k};
      EXPECT_FALSE(d.update(at(k * kCycle), pose, pose, 0.8));
    }
  }
  {  // no echo
    behaviour::StallDetector d(on_field());
    EXPECT_EQ(drive(d, 0, 100, 0.3, kMidfield, [](int, double) { return kNoEcho; }), -1);
  }
  {  // the wheels creep: under 10 cm in the longest window, 1 s
    behaviour::StallDetector d(on_field());
    EXPECT_EQ(drive(d, 0, 100, 0.09, kMidfield, held), -1);
  }
  {  // standing still
    behaviour::StallDetector d(on_field());
    EXPECT_EQ(drive(d, 0, 100, 0.0, kMidfield, held), -1);
  }
  {  // the beam jumps between two objects: the fit is poor
    behaviour::StallDetector d(on_field());
    EXPECT_EQ(drive(d, 0, 100, 0.3, kMidfield, [](int k, double) { return k % 2 == 0 ? 0.5 : 0.9; }), -1);
  }
}

TEST(StallDetector, ImpossibleSettingsAreRefused) {
  behaviour::StallDetectorConfig c;
  c.window_s = 0.0;
  EXPECT_THROW(behaviour::StallDetector{c}, std::invalid_argument);
  c = {};
  c.stalled_share = 0.0;
  EXPECT_THROW(behaviour::StallDetector{c}, std::invalid_argument);
  c = {};
  c.stalled_share = 1.0;
  EXPECT_THROW(behaviour::StallDetector{c}, std::invalid_argument);
  c = {};
  c.min_travel_m = -0.05;
  EXPECT_THROW(behaviour::StallDetector{c}, std::invalid_argument);
}

TEST(StallDetector, UpdatesAllocateNothing) {
  behaviour::StallDetector d(on_field());
  const auto before = touchline::testing::heap_allocations();
  for (int first = 0; first < 500;) {  // a stall every window
    const int k = drive(d, first, 500 - first, 0.3, kMidfield, [&](int, double) { return d.expected_echo(kMidfield).range_m; });
    first = k < 0 ? 500 : k + 1;
  }
  EXPECT_EQ(touchline::testing::heap_allocations() - before, 0u);
  EXPECT_GT(d.stalls(), 10u);
}

// A turn on the spot that ends in a start: while the beam swept, the echo rippled and
// the wheels crept (2 mm a cycle); then the robot drives off at 0.35 m/s and the echo
// comes nearer as it should. The ripple must not decide the fit: not a stall.
TEST(StallDetector, ATurnOnTheSpotThatEndsInAStartIsNotAStall) {
  std::mt19937 rng(5);
  behaviour::StallDetector d(on_field());
  double travel = 0.0;
  for (int k = 0; k < 60; ++k) {
    const bool turning = k < 30;
    travel += turning ? 0.002 : 0.35 * kCycle;
    const hal::Pose2 pose{-0.5 + travel, 0.0, turning ? 0.004 * (k - 30) : 0.0};
    const double ripple = turning ? 0.05 * std::sin(0.7 * k) : 0.0;
    EXPECT_FALSE(d.update(at(k * kCycle), pose, pose, echo(d, pose, rng) + ripple)) << k;
  }
}

// Driving past a goal's post, the robot believes itself 4 cm off where it is. Near the
// post the two poses' nearest echoes come off different walls: the true one off the
// recess's side, met at a grazing angle (it comes nearer slowly), the believed one off the
// goal's back (as fast as the robot drives). The difference then rises as in a stall.
// Such windows are not judged (the slowest rate within the pose margins counts), and no
// stall is found while the robot moves.
TEST(StallDetector, NearAGoalPostAPoseAFewCentimetresOffDoesNotMakeAStall) {
  behaviour::StallDetectorConfig c = on_field();
  // The end wall x = 0.915 broken by a mouth from y = -0.25 to 0.25, 10 cm deep.
  c.walls[0] = {{0.915, -0.61}, {0.915, -0.25}};
  c.walls[4] = {{0.915, 0.25}, {0.915, 0.61}};
  c.walls[5] = {{0.915, 0.25}, {1.015, 0.25}};
  c.walls[6] = {{1.015, 0.25}, {1.015, -0.25}};
  c.walls[7] = {{1.015, -0.25}, {0.915, -0.25}};
  c.wall_count = 8;
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.01);
  int paths_where_the_rates_differ = 0;
  for (const double heading : {0.0, 0.1, 0.25, -0.1}) {
    for (const double y : {0.2, 0.3, 0.35}) {
      behaviour::StallDetector d(c);
      bool rates_differ = false;
      for (int k = 0; k < 60; ++k) {
        const double travel = 0.3 * kCycle * k;
        const hal::Pose2 truth{-0.2 + travel * std::cos(heading), y + travel * std::sin(heading), heading};
        const hal::Pose2 believed{truth.x_m + 0.04, truth.y_m - 0.02, heading};
        const double r = d.expected_echo(truth).range_m;
        rates_differ = rates_differ || std::abs(d.expected_echo(truth).rate - d.expected_echo(believed).rate) > 0.3;
        EXPECT_FALSE(d.update(at(k * kCycle), believed, believed, r + noise(rng))) << heading << " " << y << " " << k;
      }
      paths_where_the_rates_differ += rates_differ ? 1 : 0;
    }
  }
  EXPECT_GE(paths_where_the_rates_differ, 1) << "no path meets the case the test is about";
}
