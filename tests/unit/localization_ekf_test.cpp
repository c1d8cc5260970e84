// The fusing filter (issue #9, item 3): exact updates, wrapping, gating, the guards
// against bad input, the floor and ceiling, late measurements, health, no allocation.
// The statistical tests (NEES) are in localization_ekf_nees_test.cpp.

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "heap_counter.hpp"
#include "touchline/localization/fusing_filter.hpp"
#include "touchline/localization/geometry.hpp"
#include "touchline/localization/wheel_odometry.hpp"

namespace hal = touchline::hal;
namespace loc = touchline::localization;
using loc::FilterOutcome;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

hal::Timestamp ms(std::int64_t t) { return hal::Timestamp::from_ns(t * 1'000'000); }

loc::PoseEstimate start_at(double x, double y, double theta, double var_xy = 0.01, double var_theta = 0.01) {
  loc::PoseEstimate e;
  e.pose = {x, y, theta};
  e.covariance = {var_xy, 0, 0, 0, var_xy, 0, 0, 0, var_theta};
  return e;
}

loc::OdometryIncrement step(std::int64_t t_ms, double dx, double dtheta, double var = 1e-6) {
  loc::OdometryIncrement u;
  u.stamp = ms(t_ms);
  u.dx_m = dx;
  u.dtheta_rad = dtheta;
  u.covariance = {var, 0, 0, 0, var, 0, 0, 0, var};
  return u;
}

loc::PoseFixMeasurement fix(std::int64_t t_ms, double x, double y, double theta, double var) {
  loc::PoseFixMeasurement m;
  m.stamp = ms(t_ms);
  m.pose = {x, y, theta};
  m.covariance = {var, 0, 0, 0, var, 0, 0, 0, var};
  return m;
}

loc::RangeBearingMeasurement range_bearing(std::int64_t t_ms, double lx, double ly, double range, double bearing,
                                           double var_r = 0.0025, double var_b = 4e-4) {
  loc::RangeBearingMeasurement m;
  m.stamp = ms(t_ms);
  m.landmark_x_m = lx;
  m.landmark_y_m = ly;
  m.range_m = range;
  m.bearing_rad = bearing;
  m.covariance = {var_r, 0, 0, var_b};
  return m;
}

// Symmetric, finite and positive definite.
bool healthy_covariance(const Eigen::Matrix3d& p) {
  if (!p.allFinite()) return false;
  if ((p - p.transpose()).cwiseAbs().maxCoeff() > 1e-12 * p.cwiseAbs().maxCoeff()) return false;
  return Eigen::LLT<Eigen::Matrix3d>(p).info() == Eigen::Success;
}

}  // namespace

TEST(FusingFilter, PredictsExactlyAsWheelOdometryPropagates) {
  hal::WheelGeometry g;
  g.wheel_radius_m = 0.025;
  g.wheel_base_m = 0.15;
  g.counts_per_revolution = 1000;
  g.max_wheel_speed_rad_s = 30;
  loc::WheelOdometry odo({g, 0.0005});
  const auto start = start_at(0.5, -1.0, 3.0, 1e-3, 1e-3);
  odo.reset(start);
  loc::FusingFilter filter;
  ASSERT_EQ(filter.reset(start, ms(0)), FilterOutcome::accepted);

  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> counts(-40, 60);
  hal::EncoderSample s;
  s.stamp = ms(0);
  odo.update(s);
  for (int i = 1; i <= 500; ++i) {
    s.counts[0] += counts(rng);
    s.counts[1] += counts(rng);
    s.stamp = ms(10 * i);
    odo.update(s);
    ASSERT_EQ(filter.predict(odo.last_increment()), FilterOutcome::accepted) << i;
  }
  const auto& o = odo.estimate();
  EXPECT_NEAR(filter.state()(0), o.pose.x_m, 1e-12);
  EXPECT_NEAR(filter.state()(1), o.pose.y_m, 1e-12);
  EXPECT_NEAR(hal::wrap_angle(filter.state()(2) - o.pose.theta_rad), 0.0, 1e-12);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(filter.covariance()(i, j), o.cov(i, j), 1e-15) << i << j;
  }
  EXPECT_GT(o.cov(0, 0), 1e-3);  // it did grow
  EXPECT_EQ(filter.counters().predictions, 500u);
}

TEST(FusingFilter, PoseFixUpdateIsTheClosedFormKalmanUpdate) {
  loc::FusingFilter filter;
  filter.reset(start_at(1.0, 2.0, 0.5, 0.04, 0.09), ms(0));
  // Independent axes: x' = x + a / (a + b) (z - x), P' = a b / (a + b).
  ASSERT_EQ(filter.update(fix(0, 1.3, 1.8, 0.2, 0.01)), FilterOutcome::accepted);
  EXPECT_NEAR(filter.state()(0), 1.0 + 0.04 / 0.05 * 0.3, 1e-12);
  EXPECT_NEAR(filter.state()(1), 2.0 - 0.04 / 0.05 * 0.2, 1e-12);
  EXPECT_NEAR(filter.state()(2), 0.5 - 0.09 / 0.10 * 0.3, 1e-12);
  EXPECT_NEAR(filter.covariance()(0, 0), 0.04 * 0.01 / 0.05, 1e-14);
  EXPECT_NEAR(filter.covariance()(2, 2), 0.09 * 0.01 / 0.10, 1e-14);
  EXPECT_NEAR(filter.covariance()(0, 1), 0.0, 1e-15);
  EXPECT_EQ(filter.counters().accepted, 1u);
}

TEST(FusingFilter, RangeBearingUpdatePullsTowardsTheMeasuredGeometry) {
  loc::FusingFilter filter;
  // The estimate is at (0, 0) facing +x; the landmark at (3, 0) is measured at 2.8 m
  // straight ahead: the robot is really 0.2 m further along +x.
  filter.reset(start_at(0.0, 0.0, 0.0, 0.25, 1e-4), ms(0));
  ASSERT_EQ(filter.update(range_bearing(0, 3.0, 0.0, 2.8, 0.0, 1e-4, 1e-4)), FilterOutcome::accepted);
  // Range Jacobian (-1, 0, 0): x' = 0.2 * 0.25 / (0.25 + 1e-4).
  EXPECT_NEAR(filter.state()(0), 0.2 * 0.25 / 0.2501, 1e-9);
  EXPECT_NEAR(filter.state()(1), 0.0, 1e-12);
  EXPECT_LT(filter.covariance()(0, 0), 1.01e-4);
}

TEST(FusingFilter, BearingUpdateMovesSideways) {
  loc::FusingFilter filter;
  filter.reset(start_at(0.0, 0.0, 0.0, 0.25, 1e-8), ms(0));
  // The landmark at (2, 0) seen 0.1 rad to the left: the robot is to its right (y < 0),
  // at y = -2 tan(0.1) for a heading known this well.
  for (int i = 0; i < 20; ++i) {
    ASSERT_EQ(filter.predict(step(i + 1, 0.0, 0.0, 0.0)), FilterOutcome::accepted);  // standing still
    loc::BearingMeasurement b{ms(i + 1), 2.0, 0.0, 0.1, 1e-6};
    ASSERT_EQ(filter.update(b), FilterOutcome::accepted) << i;
  }
  EXPECT_NEAR(filter.state()(1), -2.0 * std::tan(0.1), 2e-3);
}

TEST(FusingFilter, InnovationsWrapAroundPi) {
  loc::FusingFilter filter;
  filter.reset(start_at(0.0, 0.0, hal::deg_to_rad(179.0), 0.01, 0.01), ms(0));
  // A compass at -179 degrees is 2 degrees counter-clockwise, not 358 degrees clockwise.
  ASSERT_EQ(filter.update(loc::CompassMeasurement{ms(0), hal::deg_to_rad(-179.0), 0.01}), FilterOutcome::accepted);
  EXPECT_NEAR(std::abs(filter.state()(2)), std::numbers::pi, 1e-9);  // halfway: 180 degrees
  // The same for the bearing: a landmark straight behind, seen at -179.
  filter.reset(start_at(0.0, 0.0, 0.0, 1e-6, 0.01), ms(0));
  loc::BearingMeasurement b{ms(0), -2.0, 0.0, hal::deg_to_rad(-179.0), 0.01};
  ASSERT_EQ(filter.update(b), FilterOutcome::accepted);
  EXPECT_NEAR(filter.state()(2), hal::deg_to_rad(-0.5), hal::deg_to_rad(0.6));
  EXPECT_LT(filter.state()(2), 0.0);
}

TEST(FusingFilter, GatingRejectsAnOutlierThatWouldTeleportTheEstimate) {
  // The default gates are the 99.9% quantiles.
  for (int k = 1; k <= 3; ++k) {
    EXPECT_NEAR(loc::FusingFilterConfig{}.gate_chi2[static_cast<std::size_t>(k - 1)], loc::chi2_quantile(0.999, k), 1e-3);
  }
  loc::FusingFilterConfig open;
  open.gate_chi2 = {1e300, 1e300, 1e300};  // no gate
  loc::FusingFilter ungated(open);
  loc::FusingFilter gated;
  for (auto* f : {&ungated, &gated}) f->reset(start_at(1.0, 1.0, 0.0, 0.01, 0.01), ms(0));
  // A false positive: a pose fix 4 m away that is far too sure of itself.
  const auto outlier = fix(0, 4.0, -2.0, 0.0, 0.01);
  ASSERT_EQ(ungated.update(outlier), FilterOutcome::accepted);
  EXPECT_GT(std::hypot(ungated.state()(0) - 1.0, ungated.state()(1) - 1.0), 1.5);  // teleported
  const Eigen::Vector3d before = gated.state();
  EXPECT_EQ(gated.update(outlier), FilterOutcome::gated);
  EXPECT_EQ(gated.state(), before);
  // A landmark whose range is 3 m off, the same.
  EXPECT_EQ(gated.update(range_bearing(0, 4.0, 1.0, 6.0, 0.0)), FilterOutcome::gated);
  EXPECT_EQ(gated.state(), before);
  EXPECT_EQ(gated.counters().gated, 2u);
  // A consistent one still passes.
  EXPECT_EQ(gated.update(range_bearing(0, 4.0, 1.0, 3.05, 0.01)), FilterOutcome::accepted);
  EXPECT_EQ(gated.counters().accepted, 1u);
}

TEST(FusingFilter, BadInputIsRejectedByReasonAndLeavesTheStateAlone) {
  loc::FusingFilter filter;
  EXPECT_EQ(filter.predict(step(10, 0.1, 0)), FilterOutcome::not_started);
  EXPECT_EQ(filter.update(fix(0, 0, 0, 0, 1)), FilterOutcome::not_started);
  EXPECT_EQ(filter.health().state, hal::HealthState::failed);
  EXPECT_EQ(filter.reset(start_at(kNaN, 0, 0), ms(0)), FilterOutcome::non_finite);
  EXPECT_EQ(filter.reset(start_at(0, 0, 0, -1.0), ms(0)), FilterOutcome::bad_covariance);
  ASSERT_EQ(filter.reset(start_at(0.0, 0.0, 0.0), ms(0)), FilterOutcome::accepted);
  const Eigen::Vector3d x0 = filter.state();
  const Eigen::Matrix3d p0 = filter.covariance();

  EXPECT_EQ(filter.predict(step(10, kNaN, 0)), FilterOutcome::non_finite);
  EXPECT_EQ(filter.predict(step(10, 0.1, kInf)), FilterOutcome::non_finite);
  EXPECT_EQ(filter.predict(step(10, 0.1, 0, kNaN)), FilterOutcome::non_finite);
  EXPECT_EQ(filter.predict(step(10, 0.1, 0, -1e-6)), FilterOutcome::bad_covariance);
  auto asym = step(10, 0.1, 0);
  asym.covariance[1] = 1e-7;  // and [3] stays 0
  EXPECT_EQ(filter.predict(asym), FilterOutcome::bad_covariance);
  auto indefinite = step(10, 0.1, 0);
  indefinite.covariance[1] = indefinite.covariance[3] = 2e-6;  // |correlation| > 1
  EXPECT_EQ(filter.predict(indefinite), FilterOutcome::bad_covariance);
  EXPECT_EQ(filter.predict(step(10, 1e6, 0)), FilterOutcome::implausible);
  EXPECT_EQ(filter.predict(step(0, 0.1, 0)), FilterOutcome::out_of_order);

  EXPECT_EQ(filter.update(loc::CompassMeasurement{ms(0), kNaN, 0.01}), FilterOutcome::non_finite);
  EXPECT_EQ(filter.update(loc::CompassMeasurement{ms(0), 0.1, 0.0}), FilterOutcome::bad_covariance);
  EXPECT_EQ(filter.update(loc::CompassMeasurement{ms(0), 0.1, -0.01}), FilterOutcome::bad_covariance);
  EXPECT_EQ(filter.update(loc::BearingMeasurement{ms(0), kInf, 0, 0.1, 0.01}), FilterOutcome::non_finite);
  EXPECT_EQ(filter.update(loc::BearingMeasurement{ms(0), 0.0, 0.0, 0.1, 0.01}), FilterOutcome::degenerate);
  EXPECT_EQ(filter.update(range_bearing(0, 1e200, 0, 1.0, 0.0)), FilterOutcome::degenerate);
  EXPECT_EQ(filter.update(range_bearing(0, 2, 0, -1.0, 0.0)), FilterOutcome::degenerate);
  EXPECT_EQ(filter.update(range_bearing(0, 2, 0, 2.0, 0.0, 0.0, 1e-4)), FilterOutcome::bad_covariance);
  EXPECT_EQ(filter.update(fix(0, 0, 0, kNaN, 0.01)), FilterOutcome::non_finite);
  EXPECT_EQ(filter.update(fix(0, 0, 0, 0, 0.0)), FilterOutcome::bad_covariance);
  EXPECT_EQ(filter.update(fix(0, 1e300, 0, 0, 0.01)), FilterOutcome::gated);

  EXPECT_EQ(filter.state(), x0);
  EXPECT_EQ(filter.covariance(), p0);
  const auto& c = filter.counters();
  EXPECT_EQ(c.not_started, 2u);
  EXPECT_EQ(c.non_finite, 3u + 4u);
  EXPECT_EQ(c.bad_covariance, 1u + 3u + 4u);
  EXPECT_EQ(c.implausible, 1u);
  EXPECT_EQ(c.out_of_order, 1u);
  EXPECT_EQ(c.degenerate, 3u);
  EXPECT_EQ(c.gated, 1u);
  EXPECT_EQ(c.accepted, 0u);
  EXPECT_EQ(filter.health().state, hal::HealthState::degraded);  // 13 rejected in a row
  EXPECT_EQ(filter.health().message, "measurements rejected in a row");
  ASSERT_EQ(filter.update(fix(0, 0.01, 0, 0, 0.01)), FilterOutcome::accepted);
  EXPECT_EQ(filter.health().state, hal::HealthState::ok);
}

// A differential drive's step covariance is singular: no sideways motion, x and theta
// fully correlated. Computed with fused multiply-adds (aarch64), the entries that are zero in
// exact arithmetic come out as rounding residues, different on each side of the diagonal,
// and the zero minors as minus a residue's square; such a step is still a step. (Failed on
// arm64 under qemu before the tolerances were taken relative to the matrix's size.)
TEST(FusingFilter, ASingularStepCovarianceWithRoundingResiduesIsAccepted) {
  loc::FusingFilter filter;
  ASSERT_EQ(filter.reset(start_at(0.0, 0.0, 0.0), ms(0)), FilterOutcome::accepted);
  auto u = step(10, 0.1, 0.02);
  const double vx = 4e-6, vt = 9e-6, cxt = std::sqrt(vx * vt);  // correlation 1
  u.covariance = {vx, 3e-23, cxt, -2e-23, 0.0, 1e-22, cxt, -1e-22, vt};
  EXPECT_EQ(filter.predict(u), FilterOutcome::accepted);
  // A residue is not a licence: a real asymmetry or a correlation past 1 is still refused.
  auto asym = step(20, 0.1, 0.0);
  asym.covariance = {vx, 0.0, cxt, 0.0, 0.0, 0.0, 0.9 * cxt, 0.0, vt};
  EXPECT_EQ(filter.predict(asym), FilterOutcome::bad_covariance);
  auto past_one = step(20, 0.1, 0.0);
  past_one.covariance = {vx, 0.0, 1.001 * cxt, 0.0, 0.0, 0.0, 1.001 * cxt, 0.0, vt};
  EXPECT_EQ(filter.predict(past_one), FilterOutcome::bad_covariance);
}

// robot_localization's users fuse odometry that marks unused axes with the largest double as
// their variance and get NaNs (e.g. yujinrobot/kobuki#383). Here such an axis is simply
// not learnt from: the others update as usual, nothing overflows.
TEST(FusingFilter, TheLargestDoubleAsAVarianceMeansUnknownNotPoison) {
  loc::FusingFilter filter;
  filter.reset(start_at(0.0, 0.0, 0.3, 0.04, 0.01), ms(0));
  constexpr double kMax = std::numeric_limits<double>::max();
  auto m = fix(0, 0.1, -0.1, -2.0, 0.01);
  m.covariance[8] = kMax;
  ASSERT_EQ(filter.update(m), FilterOutcome::accepted);
  EXPECT_NEAR(filter.state()(0), 0.1 * 0.04 / 0.05, 1e-12);
  EXPECT_NEAR(filter.state()(1), -0.1 * 0.04 / 0.05, 1e-12);
  EXPECT_NEAR(filter.state()(2), 0.3, 1e-12);
  EXPECT_NEAR(filter.covariance()(2, 2), 0.01, 1e-12);
  EXPECT_TRUE(healthy_covariance(filter.covariance()));
  // The same in odometry: an axis of unknown motion ends at the ceiling, finite.
  auto u = step(10, 0.1, 0.0);
  u.covariance[4] = kMax;
  ASSERT_EQ(filter.predict(u), FilterOutcome::accepted);
  EXPECT_LE(filter.covariance()(1, 1), 100.0 * 100.0 * (1 + 1e-12));
  EXPECT_TRUE(healthy_covariance(filter.covariance()));
}

TEST(FusingFilter, TakesAMethodsPoseFixWhenItIsValid) {
  loc::FusingFilter filter;
  filter.reset(start_at(1.0, 2.0, 0.5, 0.04, 0.09), ms(0));
  loc::PoseFix fix;
  fix.method = loc::FixMethod::sanbot;
  fix.status = loc::FixStatus::ok;
  fix.stamp = ms(0);
  fix.estimate = start_at(1.3, 1.8, 0.2, 0.01, 0.01);
  ASSERT_EQ(filter.update(fix), FilterOutcome::accepted);
  EXPECT_NEAR(filter.state()(0), 1.0 + 0.04 / 0.05 * 0.3, 1e-12);  // as PoseFixMeasurement
  const Eigen::Vector3d after = filter.state();
  const auto failed = loc::invalid_fix(loc::FixMethod::sauro_two_landmarks, loc::FixStatus::parallel_bearings, ms(0));
  EXPECT_EQ(filter.update(failed), FilterOutcome::invalid_fix);
  EXPECT_EQ(filter.state(), after);
  EXPECT_EQ(filter.counters().invalid_fix, 1u);
  EXPECT_EQ(loc::to_string(FilterOutcome::invalid_fix), "invalid pose fix");
}

TEST(FusingFilter, HealthSaysWhatIsWrong) {
  loc::FusingFilter filter;
  EXPECT_EQ(filter.health().state, hal::HealthState::failed);
  filter.reset(start_at(0, 0, 0, 0.01, 0.01), ms(0));
  EXPECT_EQ(filter.health().state, hal::HealthState::ok);
  EXPECT_EQ(filter.health().message, "tracking");
  filter.reset(start_at(0, 0, 0, 0.01, 1.0), ms(0));  // heading lost: 1 rad
  EXPECT_EQ(filter.health().state, hal::HealthState::degraded);
  EXPECT_EQ(filter.health().message, "heading uncertain beyond the healthy limit");
  // A compass brings it back.
  ASSERT_EQ(filter.update(loc::CompassMeasurement{ms(0), 0.1, 0.01}), FilterOutcome::accepted);
  EXPECT_EQ(filter.health().state, hal::HealthState::ok);
}

TEST(FusingFilterConfig, ImpossibleSettingsAreRefused) {
  loc::FusingFilterConfig c;
  c.gate_chi2[1] = 0.0;
  EXPECT_THROW(loc::FusingFilter{c}, std::invalid_argument);
  c = {};
  c.floor_std_xy_m = kNaN;
  EXPECT_THROW(loc::FusingFilter{c}, std::invalid_argument);
  c = {};
  c.ceiling_std_theta_rad = c.floor_std_theta_rad / 2;
  EXPECT_THROW(loc::FusingFilter{c}, std::invalid_argument);
  c = {};
  c.max_step_m = -1.0;
  EXPECT_THROW(loc::FusingFilter{c}, std::invalid_argument);
}

TEST(FusingFilter, CovarianceStaysBetweenFloorAndCeiling) {
  loc::FusingFilter filter;
  filter.reset(start_at(0, 0, 0), ms(0));
  // Ever surer pose fixes: the covariance never falls below the floor.
  for (int i = 0; i < 200; ++i) {
    ASSERT_EQ(filter.predict(step(i + 1, 0.0, 0.0, 0.0)), FilterOutcome::accepted);
    ASSERT_EQ(filter.update(fix(i + 1, 0, 0, 0, 1e-30)), FilterOutcome::accepted) << i;
  }
  const Eigen::Vector3d floor_var(1e-8, 1e-8, 1e-10);
  for (int i = 0; i < 3; ++i) EXPECT_GE(filter.covariance()(i, i), floor_var(i) * (1 - 1e-9)) << i;
  const Eigen::Vector3d d = floor_var.cwiseSqrt().cwiseInverse();
  const Eigen::Matrix3d scaled = d.asDiagonal() * filter.covariance() * d.asDiagonal();
  EXPECT_GE(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scaled).eigenvalues().minCoeff(), 1.0 - 1e-9);
  EXPECT_GT(filter.counters().floor_applied, 0u);
  // And the filter still listens: a fix 1 mm away, as sure as the floor, moves it half way.
  ASSERT_EQ(filter.update(fix(200, 1e-4, 0, 0, 1e-8)), FilterOutcome::accepted);
  EXPECT_NEAR(filter.state()(0), 0.5e-4, 1e-6);

  // Odometry with enormous noise and no measurement: the covariance stops at the ceiling.
  for (int i = 201; i <= 300; ++i) ASSERT_EQ(filter.predict(step(i, 0.5, 0.1, 1e6)), FilterOutcome::accepted);
  EXPECT_LE(filter.covariance()(0, 0), 100.0 * 100.0 * (1 + 1e-12));
  EXPECT_LE(filter.covariance()(2, 2), 10.0 * 10.0 * (1 + 1e-12));
  EXPECT_TRUE(healthy_covariance(filter.covariance()));
  EXPECT_GT(filter.counters().ceiling_applied, 0u);
  EXPECT_EQ(filter.health().state, hal::HealthState::degraded);
  EXPECT_EQ(filter.health().message, "position uncertain beyond the healthy limit");
}

// Two filters see the same odometry and the same measurements; one gets each measurement
// in the step it was captured in, the other up to 25 steps (250 ms) late, in whatever order
// the delays give. They end the same.
TEST(FusingFilter, ALateMeasurementGivesTheSameResultAsOnTime) {
  struct Timed {
    int kind;
    std::int64_t capture_ms;
    int delay_steps;
    double a, b, c;
    double landmark_x = -3.0, landmark_y = 1.0;  // for kind 1
  };
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> delay(1, 25);
  std::uniform_int_distribution<int> kind(0, 3);
  const int steps = 400;
  std::vector<Timed> measurements;
  for (int i = 0; i < steps; ++i) {
    // Two single measurements and (every third step) a frame of four landmarks, all at
    // different capture times within the step; the frame's four share their capture time
    // and travel together, so they arrive in the same order however late.
    std::array<int, 9> offsets{1, 2, 3, 4, 5, 6, 7, 8, 9};
    std::shuffle(offsets.begin(), offsets.end(), rng);
    for (int k = 0; k < 2; ++k) {
      measurements.push_back({kind(rng), 10 * i + offsets[static_cast<std::size_t>(k)], delay(rng), u(rng), u(rng), u(rng)});
    }
    if (i % 3 == 0) {
      const int frame_delay = delay(rng);
      for (int l = 0; l < 4; ++l) {
        measurements.push_back({1, 10 * i + offsets[2], frame_delay, u(rng), u(rng), u(rng), l < 2 ? -3.0 : 3.0,
                                l % 2 == 0 ? 2.0 : -2.0});
      }
    }
  }
  // On time is in capture order.
  std::stable_sort(measurements.begin(), measurements.end(),
                   [](const Timed& a, const Timed& b) { return a.capture_ms < b.capture_ms; });
  // The robot drives a circle round (0, 0) at radius 1 m; the measurements are of that
  // circle, with noise.
  auto truth = [](std::int64_t t_ms) {
    const double a = static_cast<double>(t_ms) * 1e-3 * 0.5;
    return hal::Pose2{std::cos(a), std::sin(a), hal::wrap_angle(a + std::numbers::pi / 2)};
  };
  auto deliver = [&](loc::FusingFilter& f, const Timed& m) {
    const hal::Pose2 p = truth(m.capture_ms);
    const hal::Timestamp t = ms(m.capture_ms);
    switch (m.kind) {
      case 0: {
        const double lx = 3.0, ly = 2.0;
        const double bearing = std::atan2(ly - p.y_m, lx - p.x_m) - p.theta_rad + 0.02 * m.a;
        return f.update(loc::BearingMeasurement{t, lx, ly, bearing, 4e-4});
      }
      case 1: {
        const double lx = m.landmark_x, ly = m.landmark_y;
        const double range = std::hypot(lx - p.x_m, ly - p.y_m) + 0.05 * m.b;
        const double bearing = std::atan2(ly - p.y_m, lx - p.x_m) - p.theta_rad + 0.02 * m.a;
        return f.update(range_bearing(m.capture_ms, lx, ly, range, bearing));
      }
      case 2: return f.update(loc::CompassMeasurement{t, p.theta_rad + 0.05 * m.c, 0.0025});
      default: return f.update(fix(m.capture_ms, p.x_m + 0.1 * m.a, p.y_m + 0.1 * m.b, p.theta_rad + 0.05 * m.c, 0.01));
    }
  };
  const double w = 0.5 * 0.01;  // rad per 10 ms step
  const double chord = 2.0 * std::sin(w / 2.0);

  loc::FusingFilter on_time, late;
  for (auto* f : {&on_time, &late}) f->reset(start_at(1.0, 0.0, std::numbers::pi / 2, 0.01, 0.01), ms(0));
  std::size_t next_on_time = 0;
  std::vector<const Timed*> pending;
  std::uint64_t late_applied = 0;
  for (int i = 0; i <= steps; ++i) {
    if (i > 0) {
      // On a circle, the mid-step heading model is exact: a chord of the arc.
      const auto inc = step(10 * i, chord * (1.0 + 0.01 * u(rng)), w, 1e-6);
      ASSERT_EQ(on_time.predict(inc), FilterOutcome::accepted);
      ASSERT_EQ(late.predict(inc), FilterOutcome::accepted);
    }
    // On time: every measurement captured before the next step.
    while (next_on_time < measurements.size() && measurements[next_on_time].capture_ms < 10 * (i + 1)) {
      deliver(on_time, measurements[next_on_time]);
      pending.push_back(&measurements[next_on_time]);
      ++next_on_time;
    }
    // Late: those whose delay has run out, in whatever order that gives.
    for (auto it = pending.begin(); it != pending.end();) {
      const Timed& m = **it;
      if (m.capture_ms / 10 + m.delay_steps <= i || i == steps) {
        deliver(late, m);
        ++late_applied;
        it = pending.erase(it);
      } else {
        ++it;
      }
    }
  }
  ASSERT_EQ(late_applied, measurements.size());
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(late.state()(i), on_time.state()(i), 1e-9) << i;
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(late.covariance()(i, j), on_time.covariance()(i, j), 1e-9) << i << j;
  }
  EXPECT_EQ(late.counters().accepted, on_time.counters().accepted);
  EXPECT_EQ(late.counters().gated, on_time.counters().gated);
  EXPECT_EQ(late.counters().accepted + late.counters().gated, measurements.size());
  EXPECT_GT(late.counters().late, measurements.size() / 2);
  EXPECT_EQ(on_time.counters().late, 0u);
  // It tracked the circle, too.
  const hal::Pose2 end = truth(10 * steps);
  EXPECT_NEAR(late.state()(0), end.x_m, 0.05);
  EXPECT_NEAR(late.state()(1), end.y_m, 0.05);
}

// A late measurement changes what came after it: a fix that passed the gate before fails it
// once the earlier, surer one is in, and the counters follow.
TEST(FusingFilter, ReplayDecidesTheGateAgainAndMovesTheCounters) {
  loc::FusingFilter late, on_time;
  for (auto* f : {&late, &on_time}) {
    f->reset(start_at(0.0, 0.0, 0.0, 0.01, 0.01), ms(0));
    ASSERT_EQ(f->predict(step(10, 0.0, 0.0, 0.0)), FilterOutcome::accepted);
  }
  const auto sure = fix(5, -0.3, 0.0, 0.0, 1e-4);  // captured first
  const auto loose = fix(12, 0.3, 0.0, 0.0, 0.01);
  // Late: the loose fix first (d^2 = 0.09 / 0.02 = 4.5: accepted), then the sure one.
  ASSERT_EQ(late.update(loose), FilterOutcome::accepted);
  EXPECT_EQ(late.counters().accepted, 1u);
  ASSERT_EQ(late.update(sure), FilterOutcome::accepted);
  // Now the loose fix is 0.6 m from an estimate good to 1 cm: d^2 = 35, gated.
  EXPECT_EQ(late.counters().accepted, 1u);
  EXPECT_EQ(late.counters().gated, 1u);
  EXPECT_EQ(late.counters().late, 1u);
  EXPECT_NEAR(late.state()(0), -0.3 * 0.01 / 0.0101, 1e-12);
  // On time, in capture order: the same.
  ASSERT_EQ(on_time.update(sure), FilterOutcome::accepted);
  ASSERT_EQ(on_time.update(loose), FilterOutcome::gated);
  EXPECT_EQ(late.state(), on_time.state());
  EXPECT_EQ(late.covariance(), on_time.covariance());
}

TEST(FusingFilter, AMeasurementOlderThanTheHistoryIsRejected) {
  loc::FusingFilter filter;
  filter.reset(start_at(0, 0, 0), ms(0));
  for (int i = 1; i <= 100; ++i) filter.predict(step(10 * i, 0.01, 0.0));
  EXPECT_EQ(filter.stamp(), ms(1000));
  // 32 steps kept: the oldest is the step that ended at 690 ms.
  EXPECT_EQ(filter.oldest_stamp(), ms(1000 - 10 * (loc::FusingFilter::kHistory - 1)));
  const Eigen::Vector3d before = filter.state();
  EXPECT_EQ(filter.update(fix(689, 1.0, 0, 0, 0.01)), FilterOutcome::too_old);
  EXPECT_EQ(filter.state(), before);
  EXPECT_EQ(filter.counters().too_old, 1u);
  EXPECT_EQ(filter.update(fix(690, 1.0, 0, 0, 0.01)), FilterOutcome::accepted);
  EXPECT_EQ(filter.counters().late, 1u);
}

TEST(FusingFilter, AStepHoldsAtMostItsShareOfMeasurements) {
  loc::FusingFilter filter;
  filter.reset(start_at(0, 0, 0), ms(0));
  for (std::size_t i = 0; i < loc::FusingFilter::kMeasurementsPerStep; ++i) {
    ASSERT_EQ(filter.update(loc::CompassMeasurement{ms(0), 0.0, 1.0}), FilterOutcome::accepted);
  }
  EXPECT_EQ(filter.update(loc::CompassMeasurement{ms(0), 0.0, 1.0}), FilterOutcome::history_full);
  EXPECT_EQ(filter.counters().history_full, 1u);
  ASSERT_EQ(filter.predict(step(10, 0.01, 0)), FilterOutcome::accepted);
  EXPECT_EQ(filter.update(loc::CompassMeasurement{ms(10), 0.0, 1.0}), FilterOutcome::accepted);
}

// 10^6 random operations, a fifth of them garbage: the state stays finite and the
// covariance symmetric positive definite after every one. Unoptimised builds (Debug and
// the sanitizers, where unoptimised Eigen makes this take minutes) run the first 10^5.
#ifdef NDEBUG
constexpr int kRandomSteps = 1'000'000;
#else
constexpr int kRandomSteps = 100'000;
#endif
TEST(FusingFilter, SurvivesAMillionRandomStepsWithGarbage) {
  loc::FusingFilter filter;
  filter.reset(start_at(0, 0, 0), ms(0));
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 99);
  const double garbage[] = {kNaN, kInf, -kInf, 1e300, -1e300, 0.0, -1.0, 1e-300, 1e30, -0.0,
                            std::numeric_limits<double>::max(), std::numeric_limits<double>::denorm_min()};
  std::uniform_int_distribution<std::size_t> pick_garbage(0, std::size(garbage) - 1);
  // A value, or now and then (one in five) garbage.
  auto value = [&](double scale) { return pick(rng) < 20 ? garbage[pick_garbage(rng)] : scale * u(rng); };
  auto variance = [&](double scale) { return pick(rng) < 20 ? garbage[pick_garbage(rng)] : scale * (1.01 + u(rng)); };
  std::int64_t now_ms = 0;
  for (int i = 0; i < kRandomSteps; ++i) {
    const int op = pick(rng);
    // Captured now, a little late, or long ago.
    const std::int64_t capture = now_ms - (pick(rng) < 70 ? 0 : pick(rng) < 90 ? pick(rng) * 3 : 10'000);
    if (op < 40) {
      loc::OdometryIncrement inc;
      now_ms += pick(rng) < 2 ? 0 : 10;  // sometimes a repeated stamp
      inc.stamp = ms(now_ms);
      inc.dx_m = value(0.05);
      inc.dy_m = value(0.01);
      inc.dtheta_rad = value(0.1);
      const double vx = variance(1e-5), vy = variance(1e-5), vt = variance(1e-4);
      const double cxy = pick(rng) < 5 ? value(1e-5) : 0.0;  // sometimes an impossible correlation
      inc.covariance = {vx, cxy, 0, cxy, vy, 0, 0, 0, vt};
      filter.predict(inc);
    } else if (op < 55) {
      filter.update(loc::BearingMeasurement{ms(capture), value(5.0), value(3.0), value(4.0), variance(1e-3)});
    } else if (op < 75) {
      loc::RangeBearingMeasurement m;
      m.stamp = ms(capture);
      m.landmark_x_m = value(5.0);
      m.landmark_y_m = value(3.0);
      m.range_m = std::abs(value(6.0));
      m.bearing_rad = value(4.0);
      const double c = pick(rng) < 5 ? value(1e-2) : 0.0;
      m.covariance = {variance(1e-2), c, c, variance(1e-3)};
      filter.update(m);
    } else if (op < 85) {
      filter.update(loc::CompassMeasurement{ms(capture), value(4.0), variance(1e-2)});
    } else if (op < 99) {
      loc::PoseFixMeasurement m;
      m.stamp = ms(capture);
      m.pose = {value(5.0), value(3.0), value(4.0)};
      const double c = pick(rng) < 5 ? value(1e-2) : 0.0;
      m.covariance = {variance(1e-2), c, 0, c, variance(1e-2), 0, 0, 0, variance(1e-2)};
      filter.update(m);
    } else if (pick(rng) < 10) {
      filter.reset(start_at(value(5.0), value(3.0), value(4.0), variance(1.0), variance(1.0)), ms(now_ms));
    }
    ASSERT_TRUE(filter.state().allFinite()) << "step " << i;
    ASSERT_LE(std::abs(filter.state()(2)), std::numbers::pi) << "step " << i;
    ASSERT_TRUE(healthy_covariance(filter.covariance())) << "step " << i << "\n" << filter.covariance();
  }
  const auto& c = filter.counters();
  const auto steps = static_cast<std::uint64_t>(kRandomSteps);
  EXPECT_GT(c.predictions, steps / 10);
  EXPECT_GT(c.accepted, steps / 50);
  EXPECT_GT(c.late, steps / 100);
  for (auto n : {c.gated, c.non_finite, c.bad_covariance, c.degenerate, c.too_old, c.implausible, c.out_of_order}) {
    EXPECT_GT(n, steps / 10'000);
  }
}

TEST(FusingFilter, StepsAndLateMeasurementsAllocateNothing) {
  loc::FusingFilter filter;
  filter.reset(start_at(1.0, 0.0, 0.0), ms(0));
  const auto before = touchline::testing::heap_allocations();
  for (int i = 1; i <= 2000; ++i) {
    filter.predict(step(10 * i, 0.01, 0.01));
    filter.update(range_bearing(10 * i, 4.0, 1.0, 3.0, 0.3));
    filter.update(loc::BearingMeasurement{ms(10 * i - 95), -4.0, 1.0, 2.5, 1e-3});  // late
    filter.update(loc::CompassMeasurement{ms(10 * i - 1000), 0.0, 1e-2});           // too old
    filter.update(fix(10 * i, kNaN, 0, 0, 0.01));                                     // garbage
    (void)filter.health();
    (void)filter.estimate();
  }
  EXPECT_EQ(touchline::testing::heap_allocations(), before);
  EXPECT_GT(filter.counters().late, 1000u);
}

TEST(FusingFilter, ABearingFromASensorAheadOfTheCentreIsPredictedFromTheSensor) {
  // A camera 0.2 m ahead of the centre, robot at (1, 2) facing 60 degrees; a landmark at
  // (3, 1). The exact bearing from the camera leaves a filter at the truth where it is;
  // taken as from the centre it would not.
  const hal::Pose2 robot{1.0, 2.0, std::numbers::pi / 3};
  const double f = 0.2;
  const auto bearing_from = [&](const Eigen::Vector3d& x, double lx, double ly) {
    const double cx = x(0) + f * std::cos(x(2)), cy = x(1) + f * std::sin(x(2));
    return std::atan2(ly - cy, lx - cx) - x(2);
  };
  const Eigen::Vector3d truth(robot.x_m, robot.y_m, robot.theta_rad);
  loc::BearingMeasurement m;
  m.stamp = ms(0);
  m.landmark_x_m = 3.0;
  m.landmark_y_m = 1.0;
  m.bearing_rad = hal::wrap_angle(bearing_from(truth, 3.0, 1.0));
  m.variance_rad2 = 1e-4;
  m.sensor_forward_m = f;
  const auto start = start_at(robot.x_m, robot.y_m, robot.theta_rad, 0.01, 0.02);
  loc::FusingFilter filter;
  ASSERT_EQ(filter.reset(start, ms(0)), FilterOutcome::accepted);
  ASSERT_EQ(filter.update(m), FilterOutcome::accepted);
  EXPECT_NEAR(filter.state()(0), robot.x_m, 1e-12);
  EXPECT_NEAR(filter.state()(1), robot.y_m, 1e-12);
  EXPECT_NEAR(filter.state()(2), robot.theta_rad, 1e-12);
  // Its Jacobian, through the innovation's variance S = H P H^T + R, against a numeric H.
  Eigen::RowVector3d h;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d up = truth, down = truth;
    up(k) += 1e-6;
    down(k) -= 1e-6;
    h(k) = (bearing_from(up, 3.0, 1.0) - bearing_from(down, 3.0, 1.0)) / 2e-6;
  }
  const Eigen::Matrix3d p0 = Eigen::Vector3d(0.01, 0.01, 0.02).asDiagonal();
  const double s_numeric = (h * p0 * h.transpose())(0, 0) + 1e-4;
  EXPECT_NEAR(std::exp(filter.last_innovation().log_det_s), s_numeric, 1e-9 * s_numeric);
  auto centre = m;
  centre.sensor_forward_m = 0.0;
  loc::FusingFilter wrong;
  ASSERT_EQ(wrong.reset(start, ms(0)), FilterOutcome::accepted);
  ASSERT_EQ(wrong.update(centre), FilterOutcome::accepted);
  EXPECT_GT(std::abs(wrong.state()(2) - robot.theta_rad), 1e-3);
  m.sensor_forward_m = std::nan("");
  EXPECT_EQ(filter.update(m), FilterOutcome::non_finite);
}

// A robot pushing against an obstacle while its wheels turn: odometry carries the estimate
// 0.5 m on while the robot stays, and then every landmark is gated. With
// widen_after_gated, the covariance widens after that many in a row (the compass
// accepted in between does not count), the landmarks are let in again and the estimate
// comes back; without it, it stays lost.
TEST(FusingFilter, AfterARunOfGatedLandmarksItWidensAndComesBack) {
  for (const std::uint32_t widen : {0u, 10u}) {
    loc::FusingFilterConfig c;
    c.widen_after_gated = widen;
    loc::FusingFilter filter(c);
    filter.reset(start_at(0.0, 0.0, 0.0, 1e-4, 1e-4), ms(0));
    // 50 steps of 20 ms, 1 cm each by the wheels, with the small variance of wheels that
    // believe themselves: 0.5 m of travel that did not happen.
    for (int i = 1; i <= 50; ++i) ASSERT_EQ(filter.predict(step(20 * i, 0.01, 0.0, 1e-8)), FilterOutcome::accepted);
    // Standing at the origin: the landmark at (2, 0) is 2 m straight ahead; the compass agrees.
    for (int i = 51; i <= 100; ++i) {
      ASSERT_EQ(filter.predict(step(20 * i, 0.0, 0.0, 1e-8)), FilterOutcome::accepted);
      (void)filter.update(range_bearing(20 * i, 2.0, 0.0, 2.0, 0.0));
      (void)filter.update(loc::CompassMeasurement{ms(20 * i), 0.0, 1e-4});
    }
    if (widen == 0) {
      EXPECT_GT(filter.state()(0), 0.45) << "without widening it stays lost";
      EXPECT_EQ(filter.counters().widened, 0u);
      EXPECT_GE(filter.counters().gated, 50u);
    } else {
      EXPECT_NEAR(filter.state()(0), 0.0, 0.02) << "widened, the landmark brought it back";
      EXPECT_EQ(filter.counters().widened, 1u);
      EXPECT_EQ(filter.counters().gated, 10u);  // the run that triggered it, and none after
      EXPECT_TRUE(healthy_covariance(filter.covariance()));
    }
  }
}

// A stall: the wheels claimed 20 cm over 0.4 s that the robot did not make. Told so, the
// filter takes that travel back from the steps in the window (not the ones before or
// after), keeps the measurement applied in the window, widens by the travel taken, and
// leaves the heading alone.
TEST(FusingFilter, DiscountingAStallTakesItsTravelBackAndReplaysTheStepsAfter) {
  loc::FusingFilter filter;
  filter.reset(start_at(0.0, 0.0, 0.0, 1e-4, 1e-4), ms(0));
  // 30 steps of 20 ms, 1 cm each and a little turn; the robot was held in steps 11 to 20.
  for (int i = 1; i <= 30; ++i) {
    ASSERT_EQ(filter.predict(step(20 * i, 0.01, 0.001, 1e-8)), FilterOutcome::accepted);
    if (i == 15) (void)filter.update(loc::CompassMeasurement{ms(20 * i), 0.015, 1e-4});
  }
  const Eigen::Vector3d before = filter.state();
  const Eigen::Matrix3d p_before = filter.covariance();
  EXPECT_NEAR(filter.discount_travel(ms(200), ms(400)), 0.10, 1e-12);  // steps ending in (200, 400] ms
  EXPECT_EQ(filter.counters().travel_discounted, 1u);
  EXPECT_NEAR(filter.counters().travel_discounted_m, 0.10, 1e-12);
  // Ten steps' travel fewer along the (small) heading; the heading as before.
  EXPECT_NEAR(filter.state()(0), before(0) - 0.10, 2e-3);
  EXPECT_NEAR(filter.state()(2), before(2), 1e-9);
  // 10 steps of (1 cm)^2 more variance in x and y: about 1e-3 in all.
  EXPECT_GT(filter.covariance()(0, 0) - p_before(0, 0), 0.9e-3);
  EXPECT_GT(filter.covariance()(1, 1) - p_before(1, 1), 0.9e-3);
  EXPECT_TRUE(healthy_covariance(filter.covariance()));
  // Nothing in the window, or a window older than the history, changes nothing.
  const Eigen::Vector3d after = filter.state();
  EXPECT_EQ(filter.discount_travel(ms(1000), ms(2000)), 0.0);
  EXPECT_EQ(filter.discount_travel(ms(-500), ms(-100)), 0.0);
  EXPECT_EQ(filter.state(), after);
  EXPECT_EQ(filter.counters().travel_discounted, 1u);
}
