// Differential-drive odometry and its error propagation (Ball Blaster report, 5.1).

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "touchline/localization/differential_odometry.hpp"

namespace hal = touchline::hal;
namespace loc = touchline::localization;

namespace {
constexpr double kRadius = 0.025;
constexpr double kBase = 0.15;
constexpr double kCpr = 1000.0;

loc::DifferentialOdometry make(double k = 0.0005) { return loc::DifferentialOdometry({kRadius, kBase, kCpr, k}); }

// Counts for a wheel travel of `metres`.
std::int64_t counts(double metres) {
  return static_cast<std::int64_t>(std::llround(metres / (2 * std::numbers::pi * kRadius) * kCpr));
}

hal::EncoderSample sample(std::int64_t left, std::int64_t right) {
  hal::EncoderSample s;
  s.counts[0] = left;
  s.counts[1] = right;
  return s;
}
}  // namespace

TEST(DifferentialOdometry, StraightAhead) {
  auto odo = make();
  odo.reset({{1.0, 2.0, std::numbers::pi / 2}, {}});
  odo.update(sample(0, 0));
  const auto n = counts(0.5);
  odo.update(sample(n, n));
  const double travelled = static_cast<double>(n) * 2 * std::numbers::pi * kRadius / kCpr;
  EXPECT_NEAR(odo.estimate().pose.x_m, 1.0, 1e-12);
  EXPECT_NEAR(odo.estimate().pose.y_m, 2.0 + travelled, 1e-12);
  EXPECT_NEAR(odo.estimate().pose.theta_rad, std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(odo.distance_m(), travelled, 1e-12);
}

TEST(DifferentialOdometry, TurnsOnTheSpot) {
  auto odo = make();
  odo.reset({});
  odo.update(sample(0, 0));
  // A quarter turn: each wheel travels b * (pi/2) / 2 in opposite directions.
  const double arc = kBase * (std::numbers::pi / 2) / 2;
  const auto n = counts(arc);
  odo.update(sample(-n, n));
  const double expected = 2.0 * static_cast<double>(n) * 2 * std::numbers::pi * kRadius / kCpr / kBase;
  EXPECT_NEAR(odo.estimate().pose.theta_rad, expected, 1e-12);
  EXPECT_NEAR(odo.estimate().pose.x_m, 0.0, 1e-12);
  EXPECT_NEAR(odo.estimate().pose.y_m, 0.0, 1e-12);
}

TEST(DifferentialOdometry, ACircleInManySmallStepsClosesOnItself) {
  auto odo = make();
  odo.reset({});
  // Left wheel on a 0.3 m radius circle, right on 0.45 m: the centre on 0.375 m.
  const double r_centre = 0.375;
  const int steps = 2000;
  double left = 0, right = 0;
  odo.update(sample(0, 0));
  for (int i = 1; i <= steps; ++i) {
    const double phi = 2 * std::numbers::pi * i / steps;
    left = (r_centre - kBase / 2) * phi;
    right = (r_centre + kBase / 2) * phi;
    odo.update(sample(counts(left), counts(right)));
  }
  EXPECT_NEAR(odo.estimate().pose.x_m, 0.0, 2e-3);
  EXPECT_NEAR(odo.estimate().pose.y_m, 0.0, 2e-3);
  EXPECT_NEAR(odo.estimate().pose.theta_rad, 0.0, 2e-3);
}

TEST(DifferentialOdometry, CovarianceGrowsWithTravelAndStaysSymmetric) {
  auto odo = make(0.0005);
  odo.reset({});
  odo.update(sample(0, 0));
  double previous_trace = 0.0;
  for (int i = 1; i <= 10; ++i) {
    odo.update(sample(counts(0.1 * i), counts(0.11 * i)));
    const auto& e = odo.estimate();
    const double trace = e.cov(0, 0) + e.cov(1, 1) + e.cov(2, 2);
    EXPECT_GT(trace, previous_trace);
    previous_trace = trace;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) EXPECT_DOUBLE_EQ(e.cov(r, c), e.cov(c, r));
  }
  // Heading variance of a straight-ish run: (k|ds_r| + k|ds_l|) / b^2 summed.
  const auto& e = odo.estimate();
  const double expected_theta_var = 0.0005 * (1.0 + 1.1) / (kBase * kBase);
  EXPECT_NEAR(e.cov(2, 2), expected_theta_var, 0.01 * expected_theta_var);
}

TEST(DifferentialOdometry, StandingStillAddsNoUncertainty) {
  auto odo = make(0.05);
  odo.reset({{0, 0, 0}, {0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.001}});
  odo.update(sample(5, 5));
  odo.update(sample(5, 5));
  EXPECT_DOUBLE_EQ(odo.estimate().cov(0, 0), 0.01);
  EXPECT_DOUBLE_EQ(odo.estimate().cov(2, 2), 0.001);
}

TEST(DifferentialOdometry, RejectsImpossibleGeometry) {
  EXPECT_THROW(loc::DifferentialOdometry({0.0, kBase, kCpr, 0.05}), std::invalid_argument);
  EXPECT_THROW(loc::DifferentialOdometry({kRadius, -1.0, kCpr, 0.05}), std::invalid_argument);
  EXPECT_THROW(loc::DifferentialOdometry({kRadius, kBase, 0.0, 0.05}), std::invalid_argument);
  EXPECT_THROW(loc::DifferentialOdometry({kRadius, kBase, kCpr, -0.1}), std::invalid_argument);
}
