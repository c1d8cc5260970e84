// Pure pursuit along routes, closed and open, with stops, in the simulated world without
// noise and in virtual time.

#include <gtest/gtest.h>

#include <cmath>

#include "touchline/control/path_follower.hpp"
#include "touchline/mocks/sim_world.hpp"
#include "sim_fixtures.hpp"

namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
namespace control = touchline::control;

namespace {
// A waypoint the robot drives through.
control::Waypoint via(double x, double y) { return {x, y, std::nullopt, 0.0}; }

control::PathFollowerConfig square() {
  control::PathFollowerConfig c;
  c.route.waypoints = {via(-0.5, -0.5), via(0.5, -0.5), via(0.5, 0.5), via(-0.5, 0.5)};
  c.lookahead_m = 0.2;
  c.cruise_speed_m_s = 0.3;
  c.wheels = touchline::testing::small_differential_drive();
  return c;
}
}  // namespace

TEST(PathFollower, DrivesLapsOfASquareAndStaysNearIt) {
  mocks::SimWorldConfig wc;
  wc.field = {3.0, 3.0, true, {}};
  wc.robot.start = {-0.5, -0.5, 0.0};
  wc.robot.wheels = touchline::testing::small_differential_drive();
  wc.robot.slip_k_m = 0.0;
  wc.robot.slip_std = 0.0;
  wc.robot.radius_error_std = 0.0;
  mocks::SimWorld world(wc);
  control::PathFollower follower(square());
  double worst = 0.0;
  for (int i = 1; i <= 3000; ++i) {  // 60 s at 50 Hz
    const auto p = world.robot_pose();
    const auto cmd = follower.update(p, world.time());
    EXPECT_LE(std::abs(cmd.rad_s[0]), 30.0);  // the drive refuses anything beyond, even by an ulp
    EXPECT_LE(std::abs(cmd.rad_s[1]), 30.0);
    world.command_wheel_speeds(world.time(), cmd.rad_s[0], cmd.rad_s[1]);
    world.advance_to(hal::Timestamp::from_ns(i * 20'000'000LL));
    // Distance outside the square's outline (pure pursuit cuts corners inward).
    const double outside = std::max(std::abs(p.x_m), std::abs(p.y_m)) - 0.5;
    worst = std::max(worst, outside);
  }
  EXPECT_GE(follower.laps(), 3u);   // 4 m a lap at <= 0.3 m/s: 4 laps at most in 60 s
  EXPECT_LE(follower.laps(), 5u);
  EXPECT_LT(worst, 0.1);
}

TEST(PathFollower, TurnsTowardATargetBehind) {
  control::PathFollower f(square());
  // At the first waypoint facing away from the second: it must turn, not drive off.
  const auto cmd = f.update({-0.5, -0.5, -3.0}, {});  // the target (0.5, -0.5) is behind, a little to the left
  EXPECT_LT(cmd.rad_s[0], 0.0);  // wheels turn in opposite directions: a turn nearly on the spot,
  EXPECT_GT(cmd.rad_s[1], 0.0);  // to the left, toward the target
}

TEST(PathFollower, RejectsAPathOfOnePoint) {
  auto c = square();
  c.route.waypoints.resize(1);
  EXPECT_THROW(control::PathFollower{c}, std::invalid_argument);
}

TEST(PathFollower, AnOmniBaseFollowsTheSquareAndFacesTheWayItGoes) {
  mocks::SimWorldConfig wc;
  wc.field = {3.0, 3.0, true, {}};
  wc.robot.start = {-0.5, -0.5, 0.0};
  wc.robot.wheels = touchline::testing::three_wheel_omni();
  wc.robot.slip_k_m = 0.0;
  wc.robot.slip_std = 0.0;
  wc.robot.radius_error_std = 0.0;
  mocks::SimWorld world(wc);
  auto config = square();
  config.wheels = wc.robot.wheels;
  control::PathFollower follower(config);
  double worst = 0.0;
  double worst_heading_late = 0.0;
  for (int i = 1; i <= 3000; ++i) {
    const auto p = world.robot_pose();
    const auto cmd = follower.update(p, world.time());
    for (std::size_t w = 0; w < 3; ++w) EXPECT_LE(std::abs(cmd.rad_s[w]), 40.0);
    world.command_wheel_speeds(world.time(), cmd);
    world.advance_to(hal::Timestamp::from_ns(i * 20'000'000LL));
    worst = std::max(worst, std::max(std::abs(p.x_m), std::abs(p.y_m)) - 0.5);
    // Mid-segment (well past a corner), the heading is the segment's direction.
    const auto& t = follower.last_twist();
    if (i > 500 && std::hypot(t.vx_m_s, t.vy_m_s) > 0.0 && std::abs(t.omega_rad_s) < 0.05) {
      worst_heading_late = std::max(worst_heading_late, std::abs(std::atan2(t.vy_m_s, t.vx_m_s)));
    }
  }
  EXPECT_GE(follower.laps(), 3u);
  EXPECT_LT(worst, 0.1);
  EXPECT_LT(worst_heading_late, 0.05);  // travelling within 3 degrees of straight ahead
}

namespace {
// A robot on an open route with one stop, driven at 50 Hz in virtual time: where it was,
// and for how long, while the follower held the stop.
struct StopRun {
  double first_hold_s = -1.0, last_hold_s = -1.0;  // true time of the first and last update in the hold
  double worst_hold_position_m = 0.0;              // from the waypoint, the true pose while holding
  double worst_hold_heading_rad = 0.0;
  double furthest_x_before_leaving = -1e9;         // overshoot along the first leg
  std::uint64_t settled_updates = 0;
  hal::Pose2 end;
  bool finished = false;
  std::size_t laps = 0;
};

StopRun drive_route_with_one_stop(const hal::WheelGeometry& wheels) {
  mocks::SimWorldConfig wc;
  wc.field = {3.0, 3.0, true, {}};
  wc.robot.start = {-0.5, -0.5, 0.0};
  wc.robot.wheels = wheels;
  wc.robot.slip_k_m = 0.0;
  wc.robot.slip_std = 0.0;
  wc.robot.radius_error_std = 0.0;
  mocks::SimWorld world(wc);
  control::PathFollowerConfig c;
  c.route.loop = false;
  c.route.waypoints = {via(-0.5, -0.5), {0.5, -0.5, hal::deg_to_rad(90.0), 2.0}, via(0.5, 0.5)};
  c.lookahead_m = 0.2;
  c.cruise_speed_m_s = 0.3;
  c.wheels = wheels;
  control::PathFollower follower(c);
  StopRun r;
  bool left = false;
  for (int i = 1; i <= 1500; ++i) {  // 30 s
    const auto p = world.robot_pose();
    const auto cmd = follower.update(p, world.time());
    if (follower.phase() == control::FollowerPhase::holding) {
      const double now = world.time().seconds();
      if (r.first_hold_s < 0.0) r.first_hold_s = now;
      r.last_hold_s = now;
      r.worst_hold_position_m = std::max(r.worst_hold_position_m, std::hypot(p.x_m - 0.5, p.y_m + 0.5));
      r.worst_hold_heading_rad =
          std::max(r.worst_hold_heading_rad, std::abs(hal::wrap_angle(p.theta_rad - hal::deg_to_rad(90.0))));
    }
    if (follower.settled()) ++r.settled_updates;
    if (r.first_hold_s >= 0.0 && follower.phase() != control::FollowerPhase::holding) left = true;
    if (!left) r.furthest_x_before_leaving = std::max(r.furthest_x_before_leaving, p.x_m);
    world.command_wheel_speeds(world.time(), cmd);
    world.advance_to(hal::Timestamp::from_ns(i * 20'000'000LL));
  }
  r.end = world.robot_pose();
  r.finished = follower.finished();
  r.laps = follower.laps();
  return r;
}
}  // namespace

TEST(PathFollower, StopsOnAWaypointTurnsToItsHeadingAndHoldsForItsTime) {
  const StopRun r = drive_route_with_one_stop(touchline::testing::small_differential_drive());
  ASSERT_GE(r.first_hold_s, 0.0) << "never held the stop";
  // It braked onto the waypoint (the motors lag 50 ms behind each command): no sweep past it.
  EXPECT_LT(r.furthest_x_before_leaving, 0.5 + 0.01);
  EXPECT_GT(r.furthest_x_before_leaving, 0.5 - 0.008);
  EXPECT_LT(r.worst_hold_position_m, 0.008);
  EXPECT_LT(r.worst_hold_heading_rad, hal::deg_to_rad(1.5));  // turned to 90 degrees, within the 1 degree asked and the lag
  // Held for 2 s of virtual time: updates every 20 ms from the first held one to the last.
  EXPECT_NEAR(r.last_hold_s - r.first_hold_s, 2.0 - 0.02, 0.021);
  EXPECT_NEAR(static_cast<double>(r.settled_updates), 50.0, 1.0);  // the second half: 1 s at 50 Hz
  // Then on to the route's end, where it stops and holds.
  EXPECT_TRUE(r.finished);
  EXPECT_EQ(r.laps, 1u);
  EXPECT_NEAR(r.end.x_m, 0.5, 0.02);
  EXPECT_NEAR(r.end.y_m, 0.5, 0.015);
}

TEST(PathFollower, AnOmniBaseStopsAndTurnsTooButLeavesWithoutTurningFirst) {
  const StopRun r = drive_route_with_one_stop(touchline::testing::three_wheel_omni());
  ASSERT_GE(r.first_hold_s, 0.0);
  EXPECT_LT(r.furthest_x_before_leaving, 0.5 + 0.01);
  EXPECT_LT(r.worst_hold_position_m, 0.015);
  EXPECT_LT(r.worst_hold_heading_rad, hal::deg_to_rad(1.5));
  EXPECT_NEAR(r.last_hold_s - r.first_hold_s, 2.0 - 0.02, 0.021);
  EXPECT_TRUE(r.finished);
  EXPECT_NEAR(r.end.y_m, 0.5, 0.02);
}

TEST(PathFollower, ALoopedRouteMakesItsStopsEveryLap) {
  auto c = square();
  c.route.waypoints[2].stop_s = 0.5;  // (0.5, 0.5)
  c.route.waypoints[0].stop_s = 0.5;  // the start: made first, then at every lap's end
  control::PathFollower f(c);
  mocks::SimWorldConfig wc;
  wc.field = {3.0, 3.0, true, {}};
  wc.robot.start = {-0.5, -0.5, 0.0};
  wc.robot.wheels = c.wheels;
  mocks::SimWorld world(wc);
  for (int i = 1; i <= 2000; ++i) {  // 40 s: 4 m a lap at 0.3 m/s, with the stops and the turns
    const auto cmd = f.update(world.robot_pose(), world.time());
    world.command_wheel_speeds(world.time(), cmd);
    world.advance_to(hal::Timestamp::from_ns(i * 20'000'000LL));
  }
  EXPECT_GE(f.laps(), 2u);
  EXPECT_FALSE(f.finished());
  // Two stops a lap and the start's.
  EXPECT_GE(f.stops_made(), 2 * f.laps() + 1);
  EXPECT_LE(f.stops_made(), 2 * f.laps() + 3);
}

TEST(PathFollower, RejectsANegativeStopTime) {
  auto c = square();
  c.route.waypoints[1].stop_s = -1.0;
  EXPECT_THROW(control::PathFollower{c}, std::invalid_argument);
}

TEST(PathFollower, ADifferentialDriveTurnsInPlaceTowardTheWayOnBeforeLeavingAStop) {
  control::PathFollowerConfig c;
  c.route.loop = false;
  // Stop facing back the way it came (-x); the way on is +y.
  c.route.waypoints = {via(-0.5, 0.0), {0.0, 0.0, hal::deg_to_rad(180.0), 0.5}, via(0.0, 0.5)};
  c.lookahead_m = 0.2;
  c.wheels = touchline::testing::small_differential_drive();
  control::PathFollower f(c);
  const hal::Pose2 on_stop{0.0, 0.0, hal::deg_to_rad(180.0)};
  (void)f.update({-0.5, 0.0, 0.0}, hal::Timestamp::from_seconds(0.0));
  (void)f.update({-0.001, 0.0, 0.0}, hal::Timestamp::from_seconds(1.0));  // arrived: turning to 180
  EXPECT_EQ(f.phase(), control::FollowerPhase::turning);
  (void)f.update(on_stop, hal::Timestamp::from_seconds(2.0));  // turned: holding
  EXPECT_EQ(f.phase(), control::FollowerPhase::holding);
  EXPECT_EQ(f.stops_made(), 1u);
  (void)f.update(on_stop, hal::Timestamp::from_seconds(2.3));
  EXPECT_TRUE(f.settled());  // past half of its 0.5 s
  // Held out: it turns on the spot, to the right (from -x toward +y is -90 degrees).
  (void)f.update(on_stop, hal::Timestamp::from_seconds(2.6));
  EXPECT_EQ(f.phase(), control::FollowerPhase::departing);
  EXPECT_FALSE(f.settled());
  EXPECT_EQ(f.last_twist().vx_m_s, 0.0);
  EXPECT_LT(f.last_twist().omega_rad_s, 0.0);
  // Facing the way on, it drives.
  (void)f.update({0.0, 0.0, hal::deg_to_rad(90.0)}, hal::Timestamp::from_seconds(3.5));
  EXPECT_EQ(f.phase(), control::FollowerPhase::driving);
  EXPECT_GT(f.last_twist().vx_m_s, 0.0);
}

// The SanBot rule (paper 003 sec. 4.4): at a stop, a sensor asks the robot to turn toward
// a landmark; it turns in place to that heading and holds the whole stop time there.
TEST(PathFollower, TurnAtStopTurnsToTheAskedHeadingAndHoldsTheStopTimeAgain) {
  control::PathFollowerConfig c;
  c.route.loop = false;
  c.route.waypoints = {via(-0.5, 0.0), {0.0, 0.0, 0.0, 1.0}, via(0.5, 0.0)};
  c.lookahead_m = 0.2;
  c.wheels = touchline::testing::small_differential_drive();
  control::PathFollower f(c);
  EXPECT_FALSE(f.turn_at_stop(1.0));  // driving: not at a stop
  (void)f.update({-0.5, 0.0, 0.0}, hal::Timestamp::from_seconds(0.0));
  EXPECT_FALSE(f.turn_at_stop(1.0));
  (void)f.update({-0.001, 0.0, 0.0}, hal::Timestamp::from_seconds(1.0));  // arrived, facing its heading
  ASSERT_EQ(f.phase(), control::FollowerPhase::holding);
  (void)f.update({0.0, 0.0, 0.0}, hal::Timestamp::from_seconds(1.6));
  EXPECT_TRUE(f.settled());
  // Asked to look 40 degrees to the left: it turns left, on the spot, and is not settled.
  ASSERT_TRUE(f.turn_at_stop(hal::deg_to_rad(40.0)));
  EXPECT_FALSE(f.settled());
  (void)f.update({0.0, 0.0, 0.0}, hal::Timestamp::from_seconds(1.62));
  EXPECT_EQ(f.phase(), control::FollowerPhase::turning);
  EXPECT_EQ(f.last_twist().vx_m_s, 0.0);
  EXPECT_GT(f.last_twist().omega_rad_s, 0.0);
  // Turned: it holds there (not back at the stop's 0 degrees) for the whole 1 s again.
  const hal::Pose2 turned{0.0, 0.0, hal::deg_to_rad(40.0)};
  (void)f.update(turned, hal::Timestamp::from_seconds(2.0));
  EXPECT_EQ(f.phase(), control::FollowerPhase::holding);
  (void)f.update(turned, hal::Timestamp::from_seconds(2.4));
  EXPECT_FALSE(f.settled());
  (void)f.update(turned, hal::Timestamp::from_seconds(2.6));
  EXPECT_TRUE(f.settled());
  EXPECT_EQ(f.phase(), control::FollowerPhase::holding);
  (void)f.update(turned, hal::Timestamp::from_seconds(3.01));  // held out: leaving
  EXPECT_EQ(f.phase(), control::FollowerPhase::departing);
  EXPECT_FALSE(f.turn_at_stop(0.0));
  EXPECT_EQ(f.stops_made(), 1u);
}
