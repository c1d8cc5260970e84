// The potential field of the Ball Blaster's advanced strategy: attraction, repulsion
// weighted by the heading, the goal mouth's gap, echoes off the walls left to the map, and
// a robot driven down the field round an obstacle to its target.

#include "touchline/behaviour/potential_field.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace behaviour = touchline::behaviour;
namespace hal = touchline::hal;

namespace {
behaviour::PotentialFieldConfig field() {
  behaviour::PotentialFieldConfig c;
  c.field_length_m = 1.83;
  c.field_width_m = 1.22;
  c.body_radius_m = 0.1;
  return c;
}
hal::Timestamp at(double s) { return hal::Timestamp::from_seconds(s); }
}  // namespace

TEST(PotentialField, FarFromEverythingItIsTheDistanceToTheTargetAndDrivesStraightAtIt) {
  const behaviour::PotentialField f(field());
  EXPECT_NEAR(f.potential({0.0, 0.0, 0.0}, {0.3, 0.4}, at(0.0)), 0.5, 1e-12);
  const auto t = f.twist({0.0, 0.0, 0.0}, {0.5, 0.0}, at(0.0), 0.3, 2.0);
  EXPECT_NEAR(t.vx_m_s, 0.3, 1e-9);
  EXPECT_NEAR(t.omega_rad_s, 0.0, 1e-9);
  // A target to the left: turn on the spot first (no speed beyond 90 degrees off).
  const auto left = f.twist({0.0, 0.0, 0.0}, {-0.3, 0.01}, at(0.0), 0.3, 2.0);
  EXPECT_EQ(left.vx_m_s, 0.0);
  EXPECT_DOUBLE_EQ(left.omega_rad_s, 2.0);
}

TEST(PotentialField, AWallPushesMostWhenTheRobotFacesItAndNotWhenItDrivesAlongIt) {
  const behaviour::PotentialField f(field());
  const std::array<double, 2> target = {0.0, 0.0};
  // 5 cm from the +x wall (centre 0.15 from it).
  const double x = 0.915 - 0.15;
  const double facing = f.potential({x, 0.0, 0.0}, target, at(0.0)) - x;
  const double along = f.potential({x, 0.0, std::numbers::pi / 2.0}, target, at(0.0)) - x;
  const double away = f.potential({x, 0.0, std::numbers::pi}, target, at(0.0)) - x;
  // k_r / 2 (1/0.05 - 1/0.2)^2 = 0.45 facing; half of it side-on; none facing away.
  EXPECT_NEAR(facing, 0.45, 1e-9);
  EXPECT_NEAR(along, 0.225, 1e-9);
  EXPECT_NEAR(away, 0.0, 1e-12);
  // Beyond the influence, nothing.
  EXPECT_NEAR(f.potential({0.915 - 0.31, 0.0, 0.0}, target, at(0.0)), 0.915 - 0.31, 1e-12);
}

TEST(PotentialField, TheGoalMouthIsAGapInItsWall) {
  behaviour::PotentialField f(field());
  const hal::Pose2 in_front{0.915 - 0.15, 0.0, 0.0};
  const std::array<double, 2> aim = {0.965, 0.0};
  const double walled = f.potential(in_front, aim, at(0.0));
  f.set_gap({0.915, 0.0}, 0.5);
  EXPECT_NEAR(f.potential(in_front, aim, at(0.0)), 0.2, 1e-12);  // the distance alone
  EXPECT_GT(walled, 0.6);
  // Beside the posts, the wall is there.
  EXPECT_GT(f.potential({0.915 - 0.15, 0.4, 0.0}, aim, at(0.0)), std::hypot(0.2, 0.4) + 0.4);
}

TEST(PotentialField, EchoesOffTheWallsAreTheMapsAndOthersAreKeptForAWhile) {
  behaviour::PotentialField f(field());
  f.add_echo(at(0.0), {0.5, 0.0, 0.0}, 0.1, 0.3);   // at x = 0.9: the wall
  EXPECT_EQ(f.obstacles(at(0.0)), 0u);
  f.add_echo(at(0.0), {0.0, 0.0, 0.0}, 0.1, 0.2);   // at x = 0.3: an obstacle
  f.add_echo(at(0.0), {0.0, 0.0, 0.0}, 0.1, 0.9);   // beyond the sonar's memory range
  EXPECT_EQ(f.obstacles(at(0.0)), 1u);
  EXPECT_EQ(f.obstacles(at(1.9)), 1u);
  EXPECT_EQ(f.obstacles(at(2.1)), 0u);  // forgotten after obstacle_memory_s
  for (int i = 0; i < 40; ++i) f.add_echo(at(3.0), {0.0, 0.0, 0.0}, 0.1, 0.2);
  EXPECT_EQ(f.obstacles(at(3.0)), behaviour::PotentialField::kObstacles);  // the oldest replaced
}

TEST(PotentialField, DrivesRoundAnObstacleToTheTarget) {
  behaviour::PotentialField f(field());
  hal::Pose2 pose{-0.6, 0.0, 0.0};
  const std::array<double, 2> obstacle = {0.0, 0.02};  // almost straight in the way
  const std::array<double, 2> target = {0.6, 0.0};
  double closest = 1e9;
  double t = 0.0;
  for (; t < 15.0 && std::hypot(pose.x_m - target[0], pose.y_m - target[1]) > 0.05; t += 0.02) {
    // The sonar sees the obstacle when it points at it (within 10 degrees).
    const double dx = obstacle[0] - pose.x_m, dy = obstacle[1] - pose.y_m;
    const double off = hal::wrap_angle(std::atan2(dy, dx) - pose.theta_rad);
    if (std::abs(off) < 0.17) f.add_echo(at(t), pose, 0.1, std::hypot(dx, dy) - 0.1);
    const auto tw = f.twist(pose, target, at(t), 0.3, 2.5);
    pose.theta_rad = hal::wrap_angle(pose.theta_rad + tw.omega_rad_s * 0.02);
    pose.x_m += tw.vx_m_s * std::cos(pose.theta_rad) * 0.02;
    pose.y_m += tw.vx_m_s * std::sin(pose.theta_rad) * 0.02;
    closest = std::min(closest, std::hypot(obstacle[0] - pose.x_m, obstacle[1] - pose.y_m));
  }
  EXPECT_LT(std::hypot(pose.x_m - target[0], pose.y_m - target[1]), 0.05) << "stuck at " << pose.x_m << ", " << pose.y_m;
  EXPECT_GT(closest, 0.1) << "the body ran into the obstacle";
  EXPECT_LT(t, 10.0);
}

TEST(PotentialField, RefusesAFieldWithoutSize) {
  auto c = field();
  c.field_width_m = 0.0;
  EXPECT_THROW(behaviour::PotentialField{c}, std::invalid_argument);
  c = field();
  c.influence_m = 0.0;
  EXPECT_THROW(behaviour::PotentialField{c}, std::invalid_argument);
}
