// Two known landmarks with range and bearing give the pose: exact, consistent with its
// covariance under noise, and refused when it cannot be computed.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "heap_counter.hpp"
#include "touchline/localization/landmark_pair_fix.hpp"

namespace hal = touchline::hal;
namespace loc = touchline::localization;

namespace {

loc::RangeBearingMeasurement seen(const hal::Pose2& robot, double lx, double ly, double sd_range, double sd_bearing) {
  const double c = std::cos(robot.theta_rad), s = std::sin(robot.theta_rad);
  const double dx = lx - robot.x_m, dy = ly - robot.y_m;
  const double x = c * dx + s * dy, y = -s * dx + c * dy;
  loc::RangeBearingMeasurement m;
  m.stamp = hal::Timestamp::from_ns(1000);
  m.landmark_x_m = lx;
  m.landmark_y_m = ly;
  m.range_m = std::hypot(x, y);
  m.bearing_rad = std::atan2(y, x);
  m.covariance = {sd_range * sd_range, 0.0, 0.0, sd_bearing * sd_bearing};
  return m;
}

}  // namespace

TEST(LandmarkPairFix, ExactFromPerfectMeasurementsEverywhere) {
  // A goal's two corners 0.3 m apart, seen from all over a 2 x 1.4 m field, facing any way.
  double worst_position = 0.0, worst_heading = 0.0;
  for (double x = -0.9; x <= 0.5; x += 0.2) {
    for (double y = -0.6; y <= 0.6; y += 0.2) {
      for (double t = -3.0; t < 3.2; t += 0.5) {
        const hal::Pose2 robot{x, y, t};
        const auto fix = loc::landmark_pair_fix(seen(robot, 0.915, 0.15, 0.01, 0.01), seen(robot, 0.915, -0.15, 0.01, 0.01));
        ASSERT_TRUE(fix.valid());
        worst_position = std::max(worst_position, std::hypot(fix.estimate.pose.x_m - x, fix.estimate.pose.y_m - y));
        worst_heading = std::max(worst_heading, std::abs(hal::wrap_angle(fix.estimate.pose.theta_rad - t)));
      }
    }
  }
  EXPECT_LT(worst_position, 1e-9);
  EXPECT_LT(worst_heading, 1e-9);
}

TEST(LandmarkPairFix, ItsCovarianceMatchesItsErrors) {
  std::mt19937_64 rng(17);
  std::normal_distribution<double> n(0.0, 1.0);
  const hal::Pose2 robot{-0.2, 0.1, 0.3};
  const double sd_r = 0.004, sd_b = 0.003;  // small: the linearisation holds
  double nees_sum = 0.0;
  int inside = 0;
  const int trials = 4000;
  for (int i = 0; i < trials; ++i) {
    auto a = seen(robot, 0.915, 0.15, sd_r, sd_b);
    auto b = seen(robot, 0.915, -0.15, sd_r, sd_b);
    a.range_m += sd_r * n(rng);
    a.bearing_rad += sd_b * n(rng);
    b.range_m += sd_r * n(rng);
    b.bearing_rad += sd_b * n(rng);
    const auto fix = loc::landmark_pair_fix(a, b);
    ASSERT_TRUE(fix.valid());
    const double nees = loc::pose_nees(fix.estimate, robot);
    nees_sum += nees;
    inside += nees <= 7.815 ? 1 : 0;
  }
  // Mean NEES of 3 dof over 4000 trials: 3 +- 0.1 (3 standard errors).
  EXPECT_NEAR(nees_sum / trials, 3.0, 0.1);
  EXPECT_NEAR(static_cast<double>(inside) / trials, 0.95, 0.015);
}

TEST(LandmarkPairFix, RefusesWhatItCannotComputeAndAllocatesNothing) {
  const hal::Pose2 robot{0.0, 0.0, 0.0};
  const auto a = seen(robot, 1.0, 0.15, 0.01, 0.01);
  const auto before = touchline::testing::heap_allocations();
  auto close = seen(robot, 1.0, 0.2, 0.01, 0.01);
  EXPECT_EQ(loc::landmark_pair_fix(a, close).status, loc::FixStatus::landmarks_too_close);
  auto bad = seen(robot, 1.0, -0.15, 0.01, 0.01);
  bad.range_m = std::nan("");
  EXPECT_EQ(loc::landmark_pair_fix(a, bad).status, loc::FixStatus::bad_measurement);
  bad = seen(robot, 1.0, -0.15, 0.01, 0.01);
  bad.covariance = {0.0, 0.0, 0.0, 1e-4};
  EXPECT_EQ(loc::landmark_pair_fix(a, bad).status, loc::FixStatus::bad_measurement);
  bad = seen(robot, 1.0, -0.15, 0.01, 0.01);
  bad.range_m = -1.0;
  const auto refused = loc::landmark_pair_fix(a, bad);
  EXPECT_EQ(refused.status, loc::FixStatus::bad_measurement);
  EXPECT_EQ(refused.method, loc::FixMethod::landmark_pair);
  const auto fine = loc::landmark_pair_fix(a, seen(robot, 1.0, -0.15, 0.01, 0.01));
  EXPECT_TRUE(fine.valid());
  EXPECT_EQ(fine.landmarks, 2u);
  EXPECT_EQ(touchline::testing::heap_allocations() - before, 0u);
  EXPECT_EQ(loc::name(loc::FixMethod::landmark_pair), "landmark_pair");
}
