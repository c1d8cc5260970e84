// The simulated world: kinematics, walls, determinism, independence of query times.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim_fixtures.hpp"
#include "touchline/mocks/sim_world.hpp"

namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
using namespace std::chrono_literals;

namespace {
mocks::SimWorldConfig ideal() { return touchline::testing::quiet_world(); }
hal::Timestamp at(double s) { return hal::Timestamp::from_seconds(s); }
}  // namespace

TEST(SimWorld, DrivesStraightAtTheWheelsRimSpeed) {
  mocks::SimWorld w(ideal());
  w.command_wheel_speeds(w.time(), 10.0, 10.0);  // 0.25 m/s
  w.advance_to(at(2.0));
  EXPECT_NEAR(w.robot_pose().x_m, 0.5, 1e-9);
  EXPECT_NEAR(w.robot_pose().y_m, 0.0, 1e-12);
  EXPECT_NEAR(w.current().wheel_angle_rad[0], 20.0, 1e-9);
  EXPECT_EQ(w.time(), at(2.0));
}

TEST(SimWorld, TurnsOnTheSpot) {
  mocks::SimWorld w(ideal());
  // omega = (v_r - v_l) / b = 2 * 0.025 * 6 / 0.15 = 2 rad/s
  w.command_wheel_speeds(w.time(), -6.0, 6.0);
  w.advance_to(at(0.5));
  EXPECT_NEAR(w.robot_pose().theta_rad, 1.0, 1e-9);
  EXPECT_NEAR(std::hypot(w.robot_pose().x_m, w.robot_pose().y_m), 0.0, 1e-12);
}

TEST(SimWorld, MotorLagIsFirstOrder) {
  auto c = ideal();
  c.robot.motor_time_constant_s = 0.1;
  mocks::SimWorld w(c);
  w.command_wheel_speeds(w.time(), 10.0, 10.0);
  w.advance_to(at(0.1));
  EXPECT_NEAR(w.current().wheel_speed_rad_s[0], 10.0 * (1.0 - std::exp(-1.0)), 1e-9);
}

TEST(SimWorld, StopsAtTheWallWhileTheWheelsTurn) {
  auto c = ideal();
  c.robot.body_radius_m = 0.1;
  mocks::SimWorld w(c);
  w.command_wheel_speeds(w.time(), 40.0, 40.0);  // 1 m/s toward +x; the wall is 2 m away
  w.advance_to(at(5.0));
  EXPECT_NEAR(w.robot_pose().x_m, 2.0 - 0.1, 1e-12);
  EXPECT_NEAR(w.current().wheel_angle_rad[0], 200.0, 1e-6);
  EXPECT_EQ(w.wall_contacts(), 1u);
}

TEST(SimWorld, DistanceToWall) {
  mocks::SimWorld w(ideal());
  EXPECT_NEAR(w.distance_to_obstacle(0.0, 0.0, 0.0), 2.0, 1e-12);
  EXPECT_NEAR(w.distance_to_obstacle(0.0, 0.0, std::numbers::pi / 2), 1.5, 1e-12);
  EXPECT_NEAR(w.distance_to_obstacle(1.0, 0.0, std::numbers::pi), 3.0, 1e-12);
  EXPECT_NEAR(w.distance_to_obstacle(0.0, 0.0, std::numbers::pi / 4), 1.5 * std::sqrt(2.0), 1e-12);
}

TEST(SimWorld, TheTrajectoryDoesNotDependOnWhenItIsObserved) {
  auto c = ideal();
  c.robot.slip_std = 0.05;
  c.robot.radius_error_std = 0.01;
  c.robot.motor_time_constant_s = 0.05;
  mocks::SimWorld coarse(c), fine(c);
  coarse.command_wheel_speeds(coarse.time(), 8.0, 9.0);
  fine.command_wheel_speeds(fine.time(), 8.0, 9.0);
  coarse.advance_to(at(3.0));
  for (int i = 1; i <= 3000; ++i) fine.advance_to(at(i * 0.001 + 0.0004));
  EXPECT_EQ(coarse.robot_pose(), fine.robot_pose());
}

TEST(SimWorld, SeedsChangeTheNoiseAndOnlyTheNoise) {
  auto c = ideal();
  c.robot.slip_std = 0.05;
  c.robot.radius_error_std = 0.01;
  auto run = [&](std::uint64_t seed) {
    auto cfg = c;
    cfg.seed = seed;
    mocks::SimWorld w(cfg);
    w.command_wheel_speeds(w.time(), 8.0, 9.0);
    w.advance_to(at(3.0));
    return w.robot_pose();
  };
  EXPECT_EQ(run(7), run(7));
  EXPECT_NE(run(7), run(8));
  const auto p = run(8);
  EXPECT_NEAR(std::hypot(p.x_m, p.y_m), 0.6, 0.2);  // still roughly where 3 s at ~0.21 m/s goes
}

TEST(SimWorld, AReadAtAPastTimeGetsThatTimesState) {
  mocks::SimWorld w(ideal());
  w.command_wheel_speeds(w.time(), 10.0, 10.0);  // 0.25 m/s
  const auto later = w.state_at(at(2.0));
  const auto past = w.state_at(at(1.0005));  // the grid point at or before: 1.000 s
  EXPECT_EQ(later.time, at(2.0));
  EXPECT_EQ(past.time, at(1.0));
  EXPECT_NEAR(past.pose.x_m, 0.25, 1e-9);
  EXPECT_EQ(w.time(), at(2.0));  // reading the past does not move the world back
  EXPECT_EQ(w.history_misses(), 0u);
  w.advance_to(at(10.0));
  (void)w.state_at(at(1.0));  // older than the history
  EXPECT_EQ(w.history_misses(), 1u);
}

TEST(SimWorld, TheRobotPushesTheBallAndItRollsOnAndStops) {
  auto c = ideal();
  c.robot.body_radius_m = 0.1;
  c.ball.start_m = {0.5, 0.0};
  c.ball.radius_m = 0.02;
  c.ball.rolling_decel_m_s2 = 0.5;
  mocks::SimWorld w(c);
  w.command_wheel_speeds(w.time(), 20.0, 20.0);  // 0.5 m/s at the ball
  w.advance_to(at(1.0));                         // contact at 0.76 s
  w.command_wheel_speeds(w.time(), 0.0, 0.0);
  w.advance_to(at(1.05));
  const auto pushed = w.current();
  EXPECT_GT(pushed.ball_velocity_m_s[0], 0.5);   // faster than the robot: it bounced off
  w.advance_to(at(6.0));
  const auto rest = w.current();
  EXPECT_EQ(rest.ball_velocity_m_s[0], 0.0);
  EXPECT_GT(rest.ball_m[0], 0.9);
  EXPECT_NEAR(rest.ball_m[1], 0.0, 1e-9);
}

TEST(SimWorld, TheBallBouncesOffAWall) {
  auto c = ideal();  // walls at x = +-2
  c.robot.body_radius_m = 0.1;
  c.ball.start_m = {1.5, 0.0};
  c.ball.radius_m = 0.02;
  c.ball.rolling_decel_m_s2 = 0.0;
  c.ball.restitution = 0.5;
  c.robot.start = {1.3, 0.0, 0.0};
  mocks::SimWorld w(c);
  w.command_wheel_speeds(w.time(), 40.0, 40.0);  // 1 m/s: hits the ball at once
  w.advance_to(at(0.1));
  w.command_wheel_speeds(w.time(), -40.0, -40.0);  // back off
  w.advance_to(at(1.0));
  const auto s = w.current();
  EXPECT_LT(s.ball_velocity_m_s[0], 0.0);  // came back from the wall
  EXPECT_LE(s.ball_m[0], 2.0 - 0.02);
}

TEST(SimWorld, TheBallBouncesOffAnInnerWallAndStaysInTheArea) {
  auto c = ideal();  // area edges at x = +-2
  c.robot.body_radius_m = 0.1;
  c.ball.start_m = {0.3, 0.0};
  c.ball.radius_m = 0.02;
  c.ball.rolling_decel_m_s2 = 0.0;
  c.ball.restitution = 0.5;
  c.field.walls.push_back({{1.0, -1.0}, {1.0, 1.0}});
  mocks::SimWorld w(c);
  w.command_wheel_speeds(w.time(), 40.0, 40.0);  // 1 m/s into the ball
  w.advance_to(at(0.3));
  w.command_wheel_speeds(w.time(), -40.0, -40.0);
  for (int i = 1; i <= 300; ++i) {
    w.advance_to(at(0.3 + i * 0.01));
    ASSERT_LE(w.current().ball_m[0], 1.0 - 0.02 + 1e-9) << "through the wall at " << i;
  }
  EXPECT_LT(w.current().ball_velocity_m_s[0], 0.0);  // it came back off the wall
}

TEST(SimWorld, ABallPinnedByTheRobotStaysInsideTheWalls) {
  auto c = ideal();
  c.robot.body_radius_m = 0.1;
  c.robot.start = {1.5, 0.0, 0.0};
  c.ball.start_m = {1.7, 0.0};
  c.ball.radius_m = 0.02;
  mocks::SimWorld w(c);
  w.command_wheel_speeds(w.time(), 40.0, 40.0);  // drive the ball into the wall at x = 2
  for (int i = 1; i <= 100; ++i) {
    w.advance_to(at(i * 0.01));
    ASSERT_LE(w.current().ball_m[0], 2.0 - 0.02 + 1e-9) << i;
  }
}

TEST(SimWorld, TheRollerHoldsTheBall) {
  auto c = ideal();
  c.robot.body_radius_m = 0.1;
  c.ball.start_m = {0.3, 0.0};
  c.ball.radius_m = 0.02;
  mocks::SimWorld w(c);
  w.command_roller(w.time(), true);
  w.command_wheel_speeds(w.time(), 8.0, 8.0);  // 0.2 m/s forward
  w.advance_to(at(1.5));
  ASSERT_TRUE(w.current().ball_held);
  w.command_wheel_speeds(w.time(), -8.0, 8.0);  // turn on the spot: the ball goes round with it
  w.advance_to(at(2.5));
  const auto s = w.current();
  EXPECT_TRUE(s.ball_held);
  EXPECT_NEAR(std::hypot(s.ball_m[0] - s.pose.x_m, s.ball_m[1] - s.pose.y_m), 0.12, 1e-9);
  const double bearing = std::atan2(s.ball_m[1] - s.pose.y_m, s.ball_m[0] - s.pose.x_m);
  EXPECT_NEAR(touchline::hal::wrap_angle(bearing - s.pose.theta_rad), 0.0, 1e-9);
  w.command_roller(w.time(), false);
  EXPECT_FALSE(w.current().ball_held);
}

TEST(SimWorld, AKidnapTeleportsTheRobot) {
  auto c = ideal();
  c.kidnap.at_s = 1.0;
  c.kidnap.to = {1.0, -1.0, 1.5};
  mocks::SimWorld w(c);
  w.advance_to(at(0.999));
  EXPECT_EQ(w.robot_pose(), (hal::Pose2{0.0, 0.0, 0.0}));
  w.advance_to(at(1.0));
  EXPECT_EQ(w.robot_pose(), (hal::Pose2{1.0, -1.0, 1.5}));
  EXPECT_EQ(w.kidnaps(), 1u);
}

TEST(SimWorld, InnerWallsStopTheRobotAndAreSeenAlongARay) {
  auto c = ideal();
  c.robot.body_radius_m = 0.1;
  c.field.walls.push_back({{1.0, -1.0}, {1.0, 1.0}});
  mocks::SimWorld w(c);
  EXPECT_NEAR(w.distance_to_obstacle(0.0, 0.0, 0.0), 1.0, 1e-12);
  EXPECT_NEAR(w.distance_to_obstacle(0.0, 0.0, std::numbers::pi), 2.0, 1e-12);
  w.command_wheel_speeds(w.time(), 20.0, 20.0);
  w.advance_to(at(4.0));
  EXPECT_NEAR(w.robot_pose().x_m, 0.9, 0.001);
  EXPECT_EQ(w.wall_contacts(), 1u);
}

TEST(SimWorld, AnOpenFieldHasNoWallsToSee) {
  auto c = ideal();
  c.field.walled = false;
  mocks::SimWorld w(c);
  EXPECT_TRUE(std::isinf(w.distance_to_obstacle(0.0, 0.0, 0.3)));
}

TEST(SimWorld, TheHeadSlewsAtItsSpeed) {
  auto c = ideal();
  c.head.max_speed_rad_s = 2.0;
  mocks::SimWorld w(c);
  w.command_head(w.time(), 1.0, -0.2, 0.0);
  w.advance_to(at(0.25));
  EXPECT_NEAR(w.current().head_pan_rad, 0.5, 1e-9);
  EXPECT_DOUBLE_EQ(w.current().head_tilt_rad, -0.2);
  EXPECT_TRUE(w.current().head_moving);
  w.advance_to(at(0.6));
  EXPECT_DOUBLE_EQ(w.current().head_pan_rad, 1.0);
  EXPECT_FALSE(w.current().head_moving);
}

TEST(SimWorld, DeviceSeedsDifferByNameAndBySeed) {
  auto c = ideal();
  mocks::SimWorld a(c);
  EXPECT_NE(a.device_seed("compass"), a.device_seed("sonar"));
  c.seed = 2;
  mocks::SimWorld b(c);
  EXPECT_NE(a.device_seed("compass"), b.device_seed("compass"));
}

TEST(SimWorld, RejectsAnImpossibleConfiguration) {
  auto c = ideal();
  c.field.length_m = 0.0;
  EXPECT_THROW(mocks::SimWorld{c}, std::invalid_argument);
  c = ideal();
  c.robot.start = {5.0, 0.0, 0.0};
  EXPECT_THROW(mocks::SimWorld{c}, std::invalid_argument);
}

TEST(SimWorld, AnOmniBaseDrivesSidewaysAndTurnsOnTheSpot) {
  auto c = ideal();
  c.robot.wheels = touchline::testing::three_wheel_omni();
  c.robot.start = {0.0, 0.0, std::numbers::pi / 2};
  mocks::SimWorld w(c);
  const auto k = hal::WheelKinematics::make(c.robot.wheels);
  ASSERT_TRUE(k.ok());
  w.command_wheel_speeds(w.time(), k->wheel_speeds({0.0, 0.25, 0.0}));  // 0.25 m/s to its left
  w.advance_to(at(2.0));
  EXPECT_NEAR(w.robot_pose().x_m, -0.5, 1e-9);  // facing +y, its left is -x
  EXPECT_NEAR(w.robot_pose().y_m, 0.0, 1e-9);
  EXPECT_NEAR(w.robot_pose().theta_rad, std::numbers::pi / 2, 1e-9);
  EXPECT_NEAR(w.current().lateral_m_s, 0.25, 1e-9);
  w.command_wheel_speeds(w.time(), k->wheel_speeds({0.0, 0.0, 1.0}));
  w.advance_to(at(3.0));
  EXPECT_NEAR(w.robot_pose().theta_rad, std::numbers::pi / 2 + 1.0, 1e-9);
  EXPECT_NEAR(w.robot_pose().x_m, -0.5, 1e-9);
}

// The Ball Blaster error model: over a distance s, each wheel's ground travel errs with
// variance k s; for a straight run the heading's variance is 2 k s / b^2 and the
// variance of the distance the centre travelled (the mean of the wheels') k s / 2.
TEST(SimWorld, SlipHasTheBallBlasterVarianceProportionalToDistance) {
  const double k = 0.0005;
  const int runs = 400;
  double sum_th = 0, sum_th2 = 0, sum_x = 0, sum_x2 = 0;
  for (int r = 0; r < runs; ++r) {
    auto c = ideal();
    c.robot.slip_k_m = k;
    c.seed = static_cast<std::uint64_t>(r + 1);
    mocks::SimWorld w(c);
    w.command_wheel_speeds(w.time(), 20.0, 20.0);  // 0.5 m/s: 1 m in 2 s
    double travelled = 0.0;
    for (int ms = 1; ms <= 2000; ++ms) {
      w.advance_to(at(ms * 0.001));
      travelled += w.current().speed_m_s * 0.001;
    }
    const auto p = w.robot_pose();
    sum_th += p.theta_rad;
    sum_th2 += p.theta_rad * p.theta_rad;
    sum_x += travelled;
    sum_x2 += travelled * travelled;
  }
  const double var_th = sum_th2 / runs - (sum_th / runs) * (sum_th / runs);
  const double var_x = sum_x2 / runs - (sum_x / runs) * (sum_x / runs);
  const double b = 0.15, s = 1.0;
  // 400 runs: a sample variance is within about 21 % of the truth (3 sigma).
  EXPECT_NEAR(var_th, 2 * k * s / (b * b), 0.21 * 2 * k * s / (b * b));
  EXPECT_NEAR(var_x, k * s / 2, 0.21 * k * s / 2);
  EXPECT_NEAR(sum_x / runs, 1.0, 3 * std::sqrt(k / 2 / runs) + 1e-3);
}

TEST(SimWorld, AnotherRobotStopsTheRobotAndTheBallBouncesOffIt) {
  auto c = ideal();
  c.other_robots.push_back({{1.0, 0.0}, 0.09, 0.2});
  c.ball.start_m = {0.5, 0.6};
  mocks::SimWorld w(c);
  w.command_wheel_speeds(w.time(), 20.0, 20.0);  // 0.5 m/s straight at it
  w.advance_to(at(3.0));
  // Stopped where the bodies touch (0.1 + 0.09 m apart), give or take one step's travel.
  EXPECT_NEAR(w.robot_pose().x_m, 1.0 - 0.19, 0.001);
  EXPECT_GT(w.wall_contacts(), 0u);
  EXPECT_NEAR(w.distance_to_obstacle(0.0, 0.0, 0.0), 0.91, 1e-12);
  EXPECT_NEAR(w.distance_to_obstacle(0.0, 0.0, std::numbers::pi), 2.0, 1e-12);
}

TEST(SimWorld, TheBallBouncesOffAnotherRobot) {
  auto c = ideal();
  c.other_robots.push_back({{1.5, 0.0}, 0.09, 0.2});
  c.ball.start_m = {0.3, 0.0};
  mocks::SimWorld w(c);
  w.command_wheel_speeds(w.time(), 40.0, 40.0);  // 1 m/s into the ball: it rolls on toward the robot
  w.advance_to(at(0.25));
  w.command_wheel_speeds(w.time(), -40.0, -40.0);  // back off
  bool came_back = false;
  for (int ms = 251; ms <= 3000; ++ms) {
    w.advance_to(at(ms * 0.001));
    const auto s = w.current();
    EXPECT_GE(std::hypot(s.ball_m[0] - 1.5, s.ball_m[1]), 0.09 + 0.021 - 1e-9) << ms;
    if (s.ball_velocity_m_s[0] < -0.05) came_back = true;
  }
  EXPECT_TRUE(came_back);
}

// Goals: a 0.5 m goal, 0.1 m deep, in the +x wall of the 4 m x 3 m field.
namespace {
mocks::SimWorldConfig with_goal() {
  auto c = ideal();
  c.robot.body_radius_m = 0.1;
  c.goals.push_back({{2.0, 0.0}, std::numbers::pi, 0.5, 0.1});
  c.ball.radius_m = 0.02;
  c.ball.rolling_decel_m_s2 = 0.0;
  return c;
}
}  // namespace

TEST(SimWorldGoals, ABallRolledBetweenThePostsScoresAndIsPutBackAwayFromTheRobot) {
  auto c = with_goal();
  c.ball.start_m = {0.5, 0.0};
  mocks::SimWorld w(c);
  // Hit by the robot at 1 m/s: it rolls on at 1.6 m/s through the mouth.
  w.command_wheel_speeds(w.time(), 40.0, 40.0);
  w.advance_to(at(0.6));
  w.command_wheel_speeds(w.time(), 0.0, 0.0);
  w.advance_to(at(3.0));
  ASSERT_EQ(w.goals(), 1u);
  const auto events = w.goal_events();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].goal, 0u);
  EXPECT_FALSE(events[0].carried);
  // Hit at 0.38 s, it rolls 1.5 m at 1.6 m/s to x = 2 + r.
  EXPECT_NEAR(hal::to_seconds(events[0].time - at(0.0)), 0.38 + 1.5 / 1.6, 0.05);
  const auto s = w.current();
  EXPECT_LE(std::abs(s.ball_m[0]), 0.3 * 4.0 + 1e-9);  // back in the middle of the field
  EXPECT_LE(std::abs(s.ball_m[1]), 0.3 * 3.0 + 1e-9);
  EXPECT_GT(std::hypot(s.ball_m[0] - s.pose.x_m, s.ball_m[1] - s.pose.y_m), 0.3);
  EXPECT_EQ(s.ball_velocity_m_s[0], 0.0);
}

TEST(SimWorldGoals, ABallBesideThePostsBouncesOffTheWall) {
  auto c = with_goal();
  c.ball.start_m = {0.5, 0.6};  // 0.35 m off the goal's edge
  c.robot.start = {0.0, 0.6, 0.0};
  mocks::SimWorld w(c);
  w.command_wheel_speeds(w.time(), 40.0, 40.0);
  w.advance_to(at(0.6));
  w.command_wheel_speeds(w.time(), -40.0, -40.0);  // back off, so the bounce is free
  w.advance_to(at(1.5));
  EXPECT_EQ(w.goals(), 0u);
  EXPECT_LT(w.current().ball_velocity_m_s[0], 0.0);
}

TEST(SimWorldGoals, TheRobotEntersTheGoalUpToItsBackButNotBesideIt) {
  auto c = with_goal();
  c.ball.start_m = {-1.5, 1.0};
  mocks::SimWorld in_mouth(c);
  in_mouth.command_wheel_speeds(in_mouth.time(), 40.0, 40.0);
  in_mouth.advance_to(at(4.0));
  EXPECT_NEAR(in_mouth.robot_pose().x_m, 2.0, 1e-3);  // its front at the goal's back
  auto beside = c;
  beside.robot.start = {0.0, 0.5, 0.0};
  mocks::SimWorld w(beside);
  w.command_wheel_speeds(w.time(), 40.0, 40.0);
  w.advance_to(at(4.0));
  EXPECT_NEAR(w.robot_pose().x_m, 1.9, 1e-9);  // stopped by the wall
}

TEST(SimWorldGoals, TheSonarSeesThroughTheMouthToTheGoalsBack) {
  mocks::SimWorld w(with_goal());
  EXPECT_NEAR(w.distance_to_obstacle(1.0, 0.0, 0.0), 1.1, 1e-9);  // the back, 0.1 behind the line
  EXPECT_NEAR(w.distance_to_obstacle(1.0, 0.5, 0.0), 1.0, 1e-9);  // the wall beside the post
  // Across the mouth at an angle: the goal's side.
  EXPECT_NEAR(w.distance_to_obstacle(1.95, 0.0, std::atan2(0.25, 0.1)), std::hypot(0.1, 0.25), 1e-6);
}

TEST(SimWorldGoals, ACarriedBallScoresWithTheRobotInTheMouth) {
  auto c = with_goal();
  c.ball.start_m = {0.13, 0.0};
  mocks::SimWorld w(c);
  w.command_roller(w.time(), true);
  w.command_wheel_speeds(w.time(), 8.0, 8.0);  // 0.2 m/s: takes the ball, carries it in
  w.advance_to(at(12.0));
  ASSERT_EQ(w.goals(), 1u);
  EXPECT_TRUE(w.goal_events()[0].carried);
  EXPECT_FALSE(w.current().ball_held);
}

TEST(SimWorldGoals, TurningFasterThanTheRollerHoldsFlingsTheBallOut) {
  for (const double turn_rad_s : {1.0, 3.0}) {
    auto c = with_goal();
    c.ball.start_m = {0.13, 0.0};
    c.ball.roller_max_turn_rad_s = 2.0;
    mocks::SimWorld w(c);
    w.command_roller(w.time(), true);
    w.command_wheel_speeds(w.time(), 4.0, 4.0);
    w.advance_to(at(0.3));
    ASSERT_TRUE(w.current().ball_held);
    // omega = 2 r u / b: u = omega * 0.15 / 0.05
    const double u = turn_rad_s * 0.15 / 0.05;
    w.command_wheel_speeds(w.time(), -u, u);
    w.advance_to(at(1.0));
    EXPECT_EQ(w.current().ball_held, turn_rad_s < 2.0) << turn_rad_s << " rad/s";
  }
}

// At another robot the body loses the part of its motion into it and slides on with the
// part along it; straight at it, it stays. Its wheels turn throughout.
TEST(SimWorld, TheBodySlidesRoundAnotherRobotAndStaysWhenDrivenStraightAtIt) {
  for (const double aim_deg : {0.0, 20.0}) {  // 20: its centre 14 cm off the path, the bodies 19 cm apart at contact
    SCOPED_TRACE(aim_deg);
    auto c = ideal();
    // The other robot 0.4 m ahead, `aim` to the right of the heading.
    const double aim = aim_deg * std::numbers::pi / 180.0;
    const std::array<double, 2> other{0.4 * std::cos(aim), -0.4 * std::sin(aim)};
    c.other_robots.push_back({other, 0.09, 0.2});
    mocks::SimWorld w(c);
    w.command_wheel_speeds(w.time(), 10.0, 10.0);  // 0.25 m/s
    double closest = 1.0;
    for (int ms = 1; ms <= 4000; ++ms) {
      w.advance_to(at(ms * 0.001));
      const auto p = w.robot_pose();
      closest = std::min(closest, std::hypot(p.x_m - other[0], p.y_m - other[1]));
    }
    EXPECT_NEAR(w.current().wheel_angle_rad[0], 40.0, 0.1);  // the wheels turned 1 m's worth throughout
    EXPECT_GE(closest, 0.19 - 1e-9);  // never into it
    const auto p = w.robot_pose();
    if (aim_deg == 0.0) {
      EXPECT_NEAR(p.x_m, 0.4 - 0.19, 0.001);  // held against it
      EXPECT_NEAR(p.y_m, 0.0, 1e-9);
      EXPECT_GT(w.robot_contact_s(), 3.0);
    } else {
      EXPECT_GT(p.x_m, 0.5);  // slid round it, and on
      EXPECT_GT(w.robot_contact_s(), 0.0);
      EXPECT_LT(w.robot_contact_s(), 2.0);
    }
  }
}
