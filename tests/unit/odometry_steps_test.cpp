// Odometry steps for the fusing filter: compose() is the chain of its two increments,
// and predicting with the steps gives what predicting with every increment gives.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "heap_counter.hpp"
#include "touchline/localization/fusing_filter.hpp"
#include "touchline/localization/odometry_steps.hpp"
#include "touchline/localization/wheel_odometry.hpp"

namespace hal = touchline::hal;
namespace loc = touchline::localization;
using loc::FilterOutcome;

namespace {

hal::Timestamp ms(std::int64_t t) { return hal::Timestamp::from_ns(t * 1'000'000); }

loc::OdometryIncrement increment(std::int64_t t_ms, double dx, double dy, double dtheta, std::array<double, 9> q) {
  loc::OdometryIncrement u;
  u.stamp = ms(t_ms);
  u.dx_m = dx;
  u.dy_m = dy;
  u.dtheta_rad = dtheta;
  u.covariance = q;
  return u;
}

loc::PoseEstimate start_pose() {
  loc::PoseEstimate e;
  e.pose = {0.3, -0.2, 2.5};
  e.covariance = {1e-3, 2e-4, 0, 2e-4, 2e-3, 1e-4, 0, 1e-4, 3e-3};
  return e;
}

hal::WheelGeometry differential() {
  hal::WheelGeometry g;
  g.wheel_radius_m = 0.025;
  g.wheel_base_m = 0.15;
  g.counts_per_revolution = 512;
  g.max_wheel_speed_rad_s = 30;
  return g;
}

}  // namespace

TEST(OdometryCompose, IsTheChainOfItsTwoIncrements) {
  // Large increments (a quarter turn each), full covariances: the mean must match the
  // chain exactly and the covariance to rounding, since both are the same first-order
  // propagation through the same functions.
  const auto a = increment(10, 0.4, -0.1, 1.2, {2e-4, 5e-5, 1e-5, 5e-5, 3e-4, -2e-5, 1e-5, -2e-5, 4e-4});
  const auto b = increment(20, -0.2, 0.3, -0.7, {1e-4, -3e-5, 0, -3e-5, 2e-4, 1e-5, 0, 1e-5, 5e-4});
  const auto c = loc::compose(a, b);
  EXPECT_EQ(c.stamp, b.stamp);
  EXPECT_NEAR(c.dtheta_rad, 0.5, 1e-15);

  loc::FusingFilter chained, composed;
  ASSERT_EQ(chained.reset(start_pose(), ms(0)), FilterOutcome::accepted);
  ASSERT_EQ(composed.reset(start_pose(), ms(0)), FilterOutcome::accepted);
  ASSERT_EQ(chained.predict(a), FilterOutcome::accepted);
  ASSERT_EQ(chained.predict(b), FilterOutcome::accepted);
  ASSERT_EQ(composed.predict(c), FilterOutcome::accepted);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(composed.state()(i), chained.state()(i), 1e-14) << i;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(composed.covariance()(i, j), chained.covariance()(i, j), 1e-16) << i << j;
  }
}

TEST(OdometryCompose, CovarianceMatchesMonteCarlo) {
  // Small noise, so first order is all there is: sample a and b, compose the samples,
  // compare the spread of the result with compose()'s covariance.
  const auto a = increment(10, 0.05, 0.01, 0.3, {1e-6, 0, 0, 0, 2e-6, 0, 0, 0, 4e-6});
  const auto b = increment(20, 0.04, -0.02, -0.5, {3e-6, 0, 0, 0, 1e-6, 0, 0, 0, 2e-6});
  const auto c = loc::compose(a, b);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  const int trials = 200000;
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (int t = 0; t < trials; ++t) {
    auto sa = a, sb = b;
    sa.dx_m += std::sqrt(a.covariance[0]) * n(rng);
    sa.dy_m += std::sqrt(a.covariance[4]) * n(rng);
    sa.dtheta_rad += std::sqrt(a.covariance[8]) * n(rng);
    sb.dx_m += std::sqrt(b.covariance[0]) * n(rng);
    sb.dy_m += std::sqrt(b.covariance[4]) * n(rng);
    sb.dtheta_rad += std::sqrt(b.covariance[8]) * n(rng);
    const auto s = loc::compose(sa, sb);
    const Eigen::Vector3d e(s.dx_m - c.dx_m, s.dy_m - c.dy_m, s.dtheta_rad - c.dtheta_rad);
    sum += e * e.transpose();
  }
  const Eigen::Matrix3d sample = sum / trials;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double scale = std::sqrt(c.covariance[i * 3 + i] * c.covariance[j * 3 + j]);
      EXPECT_NEAR(sample(i, j), c.covariance[i * 3 + j], 0.02 * scale) << i << j;
    }
  }
}

TEST(OdometrySteps, StepsOfTheirLengthGiveWhatEveryIncrementGives) {
  // Wheel odometry at 200 Hz, composed into 20 ms steps: the filter predicted with the
  // steps ends where the odometry does, with its covariance.
  loc::WheelOdometry odo({differential(), 0.0005});
  const auto start = start_pose();
  odo.reset(start);
  loc::OdometrySteps steps(std::chrono::milliseconds(20));
  loc::FusingFilter filter;
  ASSERT_EQ(filter.reset(start, ms(0)), FilterOutcome::accepted);
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int> counts(-3, 9);
  hal::EncoderSample s;
  std::uint64_t seen = 0;
  for (int i = 0; i <= 400; ++i) {
    s.stamp = ms(5 * i);
    s.counts[0] += i == 0 ? 0 : counts(rng);
    s.counts[1] += i == 0 ? 0 : counts(rng);
    odo.update(s);
    if (steps.add(odo.last_increment())) {
      const auto& newest = steps[steps.size() - 1];
      EXPECT_EQ(newest.sequence, ++seen);
      EXPECT_EQ(newest.increment.stamp - newest.begin, std::chrono::milliseconds(20));
      ASSERT_EQ(filter.predict(newest.increment), FilterOutcome::accepted);
    }
  }
  EXPECT_EQ(steps.closed(), 100u);  // 400 increments of 5 ms after the latch
  EXPECT_EQ(steps.size(), loc::OdometrySteps::kCapacity);
  EXPECT_EQ(steps[0].sequence, 100u - loc::OdometrySteps::kCapacity + 1);
  const auto& o = odo.estimate();
  EXPECT_NEAR(filter.state()(0), o.pose.x_m, 1e-12);
  EXPECT_NEAR(filter.state()(1), o.pose.y_m, 1e-12);
  EXPECT_NEAR(hal::wrap_angle(filter.state()(2) - o.pose.theta_rad), 0.0, 1e-12);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(filter.covariance()(i, j), o.cov(i, j), 1e-12) << i << j;
  }
}

TEST(OdometrySteps, IgnoresAnIncrementNotLaterThanTheLastAndAllocatesNothing) {
  loc::OdometrySteps steps(std::chrono::milliseconds(10));
  const std::array<double, 9> q{1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-6};
  const auto before = touchline::testing::heap_allocations();
  steps.add(increment(0, 0, 0, 0, q));
  EXPECT_FALSE(steps.add(increment(5, 0.01, 0, 0, q)));
  EXPECT_FALSE(steps.add(increment(5, 0.01, 0, 0, q)));  // same stamp: ignored
  EXPECT_FALSE(steps.add(increment(3, 0.01, 0, 0, q)));  // older: ignored
  EXPECT_TRUE(steps.add(increment(10, 0.01, 0, 0, q)));
  EXPECT_EQ(touchline::testing::heap_allocations() - before, 0u);
  EXPECT_EQ(steps.out_of_order(), 2u);
  ASSERT_EQ(steps.size(), 1u);
  EXPECT_NEAR(steps[0].increment.dx_m, 0.02, 1e-15);
  EXPECT_EQ(steps[0].begin, ms(0));
  EXPECT_THROW(loc::OdometrySteps(std::chrono::milliseconds(0)), std::invalid_argument);
}

// A late measurement's heading: dead reckoning's at its capture time, between the steps'
// ends; the newest end's up to a step length later; nothing outside.
TEST(OdometrySteps, TheHeadingAtAnInstantIsInterpolatedBetweenTheStepsEnds) {
  loc::OdometrySteps steps(std::chrono::milliseconds(10));
  const std::array<double, 9> q{};
  EXPECT_FALSE(steps.heading_at(ms(0)).has_value());
  steps.add(increment(0, 0, 0, 0, q), {0.0, 0.0, 3.10});
  for (int t = 10; t <= 40; t += 10) {
    // Turning left 0.02 rad a step across +-pi: 3.12, 3.14, -3.1232, -3.1032.
    steps.add(increment(t, 0, 0, 0.02, q), {0.0, 0.0, hal::wrap_angle(3.10 + 0.002 * t)});
  }
  ASSERT_EQ(steps.size(), 4u);
  EXPECT_FALSE(steps.heading_at(ms(9)).has_value());  // before the oldest end
  EXPECT_NEAR(*steps.heading_at(ms(10)), 3.12, 1e-12);
  EXPECT_NEAR(*steps.heading_at(ms(15)), 3.13, 1e-12);
  // Across the wrap, the short way round.
  EXPECT_NEAR(*steps.heading_at(ms(25)), hal::wrap_angle(3.15), 1e-12);
  EXPECT_NEAR(*steps.heading_at(ms(40)), hal::wrap_angle(3.18), 1e-12);
  EXPECT_NEAR(*steps.heading_at(ms(50)), hal::wrap_angle(3.18), 1e-12);  // a step length on: the newest
  EXPECT_FALSE(steps.heading_at(ms(51)).has_value());
}
