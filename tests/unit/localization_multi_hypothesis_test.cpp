// The multi-hypothesis filter (issue #9, item 4), and the innovation FusingFilter reports
// for it.
//
// The world tests run in virtual time on mocks::SimWorld: a differential drive on a 9 x 6 m
// field with eight poles, encoders read as whole counts through WheelOdometry, and two
// percept oracles: a front camera (60 degrees, 5 m, 5% range noise, 0.02 rad, recognition
// 0.9, 2% false positives) whose range-and-bearing observations arrive 60 ms late, and an
// omnidirectional one (all round, 6 m, no false positives) whose bearings and a compass
// reading (0.05 rad) make a SAURO least-squares fix every 0.5 s. The poles are placed
// symmetrically: every one has a twin rotated by 180 degrees about the centre.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "heap_counter.hpp"
#include "sim_fixtures.hpp"
#include "touchline/localization/fusing_filter.hpp"
#include "touchline/localization/geometry.hpp"
#include "touchline/localization/multi_hypothesis_filter.hpp"
#include "touchline/localization/sauro.hpp"
#include "touchline/localization/wheel_odometry.hpp"
#include "touchline/mocks/percept_oracle.hpp"
#include "touchline/mocks/sim_world.hpp"

namespace hal = touchline::hal;
namespace loc = touchline::localization;

namespace {

namespace mocks = touchline::mocks;
namespace field = touchline::field;

constexpr double kPi = std::numbers::pi;
constexpr std::array<std::array<double, 2>, 8> kPoles{{
    {4.5, 3.0}, {-4.5, -3.0}, {4.5, -3.0}, {-4.5, 3.0}, {0.0, 3.0}, {0.0, -3.0}, {4.5, 0.0}, {-4.5, 0.0}}};

hal::Timestamp at_tick(int tick) { return hal::Timestamp::from_ns(10'000'000LL * tick); }

loc::PoseEstimate estimate(const hal::Pose2& p, double sxy, double st) {
  loc::PoseEstimate e;
  e.pose = p;
  e.covariance = {sxy * sxy, 0, 0, 0, sxy * sxy, 0, 0, 0, st * st};
  return e;
}

double position_error(const loc::PoseEstimate& e, const hal::Pose2& truth) {
  return std::hypot(e.pose.x_m - truth.x_m, e.pose.y_m - truth.y_m);
}
double heading_error(const loc::PoseEstimate& e, const hal::Pose2& truth) {
  return std::abs(hal::wrap_angle(e.pose.theta_rad - truth.theta_rad));
}

// The robot on a circle of 1.2 m radius at 0.4 m/s (counter-clockwise), both cameras, the
// odometry, and the queue of late observations.
class Rig {
 public:
  struct Observation {
    loc::RangeBearingMeasurement m;
    std::uint16_t pole = 0;
  };

  Rig(std::uint64_t seed, hal::Pose2 start, double kidnap_at_s = -1.0, hal::Pose2 kidnap_to = {})
      : world_(world_config(seed, start, kidnap_at_s, kidnap_to)),
        front_(world_, poles(), front_config(), 900 + seed),
        omni_(world_, poles(), omni_config(), 1900 + seed),
        odometry_({world_config(seed, start, kidnap_at_s, kidnap_to).robot.wheels, 0.0005}),
        rng_(77 + seed) {
    odometry_.reset(estimate(start, 0.1, 0.1));
    odometry_.update(encoders(hal::Timestamp{}));
  }

  // Drives 10 ms; the odometry increment of the step.
  loc::OdometryIncrement step() {
    ++tick_;
    const hal::Timestamp now = at_tick(tick_);
    const hal::WheelGeometry& g = wheels();
    const double v = 0.4, w = v / 1.2;
    world_.command_wheel_speeds(now - std::chrono::milliseconds(10), (v - w * g.wheel_base_m / 2) / g.wheel_radius_m,
                                (v + w * g.wheel_base_m / 2) / g.wheel_radius_m);
    world_.advance_to(now);
    odometry_.update(encoders(now));
    if (tick_ % 5 == 0) {  // 20 frames a second, 60 ms late
      std::array<field::LandmarkObservation, 16> seen{};
      const std::size_t n = front_.observe(now, seen);
      for (std::size_t i = 0; i < n; ++i) {
        const field::LandmarkObservation& o = seen[i];
        const auto p = front_.position(o.kind, o.index);
        Observation ob;
        ob.m.stamp = o.stamp;
        ob.m.landmark_x_m = p[0];
        ob.m.landmark_y_m = p[1];
        ob.m.range_m = o.range_m;
        ob.m.bearing_rad = o.bearing_rad;
        ob.m.covariance = {o.range_std_m * o.range_std_m, 0, 0, o.bearing_std_rad * o.bearing_std_rad};
        ob.pole = o.index;
        queue_.push_back({tick_ + 6, ob});
      }
    }
    return odometry_.last_increment();
  }

  // The observations due now (captured 60 ms ago).
  std::vector<Observation> due() {
    std::vector<Observation> out;
    for (auto it = queue_.begin(); it != queue_.end();) {
      if (it->due <= tick_) {
        out.push_back(it->o);
        it = queue_.erase(it);
      } else {
        ++it;
      }
    }
    return out;
  }

  // A compass reading of the true heading.
  loc::CompassMeasurement compass() {
    return {now(), hal::wrap_angle(truth().theta_rad + 0.05 * n01_(rng_)), 0.05 * 0.05};
  }

  // SAURO's least-squares fix from the omnidirectional camera's bearings and a compass
  // reading of its own.
  loc::PoseFix fix() {
    std::array<field::LandmarkObservation, 16> seen{};
    const std::size_t n = omni_.observe(now(), seen);
    std::vector<loc::LandmarkBearing> bearings;
    for (std::size_t i = 0; i < n; ++i) {
      const auto p = omni_.position(seen[i].kind, seen[i].index);
      bearings.push_back({Eigen::Vector2d(p[0], p[1]), seen[i].bearing_rad, seen[i].bearing_std_rad});
    }
    const loc::CompassReading c{hal::wrap_angle(truth().theta_rad + 0.05 * n01_(rng_)), 0.05};
    return loc::sauro_least_squares(bearings, c, now());
  }

  // The truth with Gaussian noise of (sxy, st), as a valid fix: a stand-in for a method
  // whose features cannot tell the halves apart (field lines, uncoloured posts).
  loc::PoseFix noisy_fix(double sxy, double st) {
    loc::PoseFix f;
    const hal::Pose2 t = truth();
    f.estimate = estimate({t.x_m + sxy * n01_(rng_), t.y_m + sxy * n01_(rng_), hal::wrap_angle(t.theta_rad + st * n01_(rng_))},
                          sxy, st);
    f.status = loc::FixStatus::ok;
    f.stamp = now();
    return f;
  }

  hal::Pose2 truth() { return world_.state_at(now()).pose; }
  hal::Timestamp now() const { return at_tick(tick_); }
  int tick() const { return tick_; }
  std::uint64_t wall_contacts() const { return world_.wall_contacts(); }
  std::mt19937_64& rng() { return rng_; }

 private:
  struct Pending {
    int due;
    Observation o;
  };

  static mocks::SimWorldConfig world_config(std::uint64_t seed, hal::Pose2 start, double kidnap_at_s,
                                            hal::Pose2 kidnap_to) {
    mocks::SimWorldConfig wc = touchline::testing::quiet_world(9.0, 6.0);
    wc.robot.slip_k_m = 0.0005;
    wc.robot.motor_time_constant_s = 0.05;
    wc.seed = 500 + seed;
    wc.robot.start = start;
    wc.kidnap.at_s = kidnap_at_s;
    wc.kidnap.to = kidnap_to;
    return wc;
  }
  static field::Field poles() {
    field::Field f;
    f.length_m = 9.0;
    f.width_m = 6.0;
    for (const auto& l : kPoles) {
      field::Pole pole;
      pole.position = {l[0], l[1]};
      pole.segments = {field::Rgb{}};
      f.poles.push_back(pole);
    }
    return f;
  }
  static mocks::PerceptOracleConfig front_config() {
    mocks::PerceptOracleConfig c;
    c.use_head = false;
    c.max_range_m = 5.0;
    c.false_positive_rate = 0.02;
    return c;
  }
  static mocks::PerceptOracleConfig omni_config() {
    mocks::PerceptOracleConfig c;
    c.use_head = false;
    c.fov_rad = 2 * kPi;
    c.max_range_m = 6.0;
    c.false_positive_rate = 0.0;
    return c;
  }
  const hal::WheelGeometry& wheels() const { return wheels_; }
  hal::EncoderSample encoders(hal::Timestamp t) {
    const auto s = world_.state_at(t);
    hal::EncoderSample e;
    e.stamp = t;
    for (std::size_t w = 0; w < 2; ++w) {
      e.counts[w] = static_cast<std::int64_t>(std::floor(s.wheel_angle_rad[w] / (2 * kPi) * wheels_.counts_per_revolution));
    }
    return e;
  }

  mocks::SimWorld world_;
  hal::WheelGeometry wheels_ = touchline::testing::quiet_world(9.0, 6.0).robot.wheels;
  mocks::PerceptOracle front_;
  mocks::PerceptOracle omni_;
  loc::WheelOdometry odometry_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> n01_{0.0, 1.0};
  std::vector<Pending> queue_;
  int tick_ = 0;
};

}  // namespace

// ---- FusingFilter::last_innovation ----

TEST(FusingFilterInnovation, CompassInnovationIsTheClosedForm) {
  loc::FusingFilter f;
  ASSERT_EQ(f.reset(estimate({1.0, 2.0, 0.3}, 0.1, 0.2), hal::Timestamp{}), loc::FilterOutcome::accepted);
  EXPECT_EQ(f.last_innovation().dimension, 0);
  ASSERT_EQ(f.update(loc::CompassMeasurement{hal::Timestamp{}, 0.5, 0.01}), loc::FilterOutcome::accepted);
  // nu = 0.2, S = 0.04 + 0.01.
  EXPECT_EQ(f.last_innovation().dimension, 1);
  EXPECT_NEAR(f.last_innovation().nis, 0.04 / 0.05, 1e-12);
  EXPECT_NEAR(f.last_innovation().log_det_s, std::log(0.05), 1e-12);
  // Gated: the innovation is still reported, beyond the gate.
  ASSERT_EQ(f.update(loc::CompassMeasurement{hal::Timestamp{}, 0.3 + kPi / 2, 1e-4}), loc::FilterOutcome::gated);
  EXPECT_EQ(f.last_innovation().dimension, 1);
  EXPECT_GT(f.last_innovation().nis, f.config().gate_chi2[0]);
  // Refused by its checks: dimension 0.
  EXPECT_EQ(f.update(loc::CompassMeasurement{hal::Timestamp{}, NAN, 0.01}), loc::FilterOutcome::non_finite);
  EXPECT_EQ(f.last_innovation().dimension, 0);
  loc::PoseFix invalid;
  EXPECT_EQ(f.update(invalid), loc::FilterOutcome::invalid_fix);
  EXPECT_EQ(f.last_innovation().dimension, 0);
}

TEST(FusingFilterInnovation, PoseFixInnovationIsTheClosedForm) {
  loc::FusingFilter f;
  ASSERT_EQ(f.reset(estimate({0.0, 0.0, 0.0}, 0.1, 0.1), hal::Timestamp{}), loc::FilterOutcome::accepted);
  ASSERT_EQ(f.update(loc::PoseFixMeasurement{hal::Timestamp{}, {0.1, -0.2, 0.05}, {0.03, 0, 0, 0, 0.03, 0, 0, 0, 0.03}}),
            loc::FilterOutcome::accepted);
  // S = diag(0.04, 0.04, 0.04).
  EXPECT_EQ(f.last_innovation().dimension, 3);
  EXPECT_NEAR(f.last_innovation().nis, (0.01 + 0.04 + 0.0025) / 0.04, 1e-12);
  EXPECT_NEAR(f.last_innovation().log_det_s, 3 * std::log(0.04), 1e-12);
}

// A late measurement's innovation is the one it has at its capture time: the same as
// when it arrives on time, not that of the measurement replayed last.
TEST(FusingFilterInnovation, LateMeasurementReportsItsOwnInnovation) {
  loc::FusingFilter on_time, late;
  const auto start = estimate({0.0, 0.0, 0.0}, 0.2, 0.1);
  ASSERT_EQ(on_time.reset(start, hal::Timestamp{}), loc::FilterOutcome::accepted);
  ASSERT_EQ(late.reset(start, hal::Timestamp{}), loc::FilterOutcome::accepted);
  const loc::RangeBearingMeasurement m{at_tick(3), 3.0, 1.0, 3.1, 0.35, {0.0025, 0, 0, 4e-4}};
  loc::Innovation expected;
  for (int i = 1; i <= 8; ++i) {
    loc::OdometryIncrement u;
    u.stamp = at_tick(i);
    u.dx_m = 0.01;
    u.covariance = {1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-6};
    ASSERT_EQ(on_time.predict(u), loc::FilterOutcome::accepted);
    ASSERT_EQ(late.predict(u), loc::FilterOutcome::accepted);
    const loc::CompassMeasurement c{at_tick(i), 0.01 * i, 0.01};
    on_time.update(c);
    late.update(c);
    if (i == 3) {
      ASSERT_EQ(on_time.update(m), loc::FilterOutcome::accepted);
      expected = on_time.last_innovation();
    }
  }
  ASSERT_EQ(late.update(m), loc::FilterOutcome::accepted);
  EXPECT_EQ(late.counters().late, 1u);
  EXPECT_EQ(late.last_innovation().dimension, 2);
  EXPECT_NEAR(late.last_innovation().nis, expected.nis, 1e-12);
  EXPECT_NEAR(late.last_innovation().log_det_s, expected.log_det_s, 1e-12);
}

TEST(FusingFilterInnovation, CheckIsWhatPredictRefuses) {
  loc::OdometryIncrement u;
  u.dx_m = NAN;
  EXPECT_EQ(loc::FusingFilter::check(u, {}), loc::FilterOutcome::non_finite);
  u.dx_m = 3.0;
  EXPECT_EQ(loc::FusingFilter::check(u, {}), loc::FilterOutcome::implausible);
  u.dx_m = 0.1;
  u.covariance[0] = -1.0;
  EXPECT_EQ(loc::FusingFilter::check(u, {}), loc::FilterOutcome::bad_covariance);
  u.covariance[0] = 1e-6;
  EXPECT_EQ(loc::FusingFilter::check(u, {}), loc::FilterOutcome::accepted);
}

// ---- the filter's own arithmetic ----

// Two hypotheses, one compass reading: the weights change by the ratio of the two
// Gaussian likelihoods, N(nu_i; 0, S_i).
TEST(MultiHypothesisFilter, WeightsFollowTheGaussianLikelihood) {
  loc::MultiHypothesisFilter f;
  ASSERT_EQ(f.reset(estimate({1.0, 0.0, 0.0}, 0.1, 0.1), hal::Timestamp{}), loc::FilterOutcome::accepted);
  ASSERT_EQ(f.add(estimate({-1.0, 0.0, 0.2}, 0.1, 0.2), hal::Timestamp{}), loc::FilterOutcome::accepted);
  ASSERT_EQ(f.hypotheses(), 2u);
  EXPECT_NEAR(f.hypothesis(0).weight, 0.5, 1e-12);
  ASSERT_EQ(f.update(loc::CompassMeasurement{hal::Timestamp{}, 0.05, 0.01}), loc::FilterOutcome::accepted);
  auto gauss = [](double nu, double s) { return std::exp(-0.5 * nu * nu / s) / std::sqrt(2 * kPi * s); };
  const double a = gauss(0.05, 0.01 + 0.01), b = gauss(0.05 - 0.2, 0.04 + 0.01);
  EXPECT_NEAR(f.hypothesis(0).weight, a / (a + b), 1e-12);
  EXPECT_NEAR(f.hypothesis(1).weight, b / (a + b), 1e-12);
  EXPECT_EQ(f.best_id(), f.hypothesis(0).id);
  // A gated reading counts as one at the gate's edge: both are gated by a reading pi/2
  // off, and the weights move only by the ratio of their sqrt(det S).
  const double w0 = f.hypothesis(0).weight;
  EXPECT_EQ(f.update(loc::CompassMeasurement{hal::Timestamp{}, kPi / 2, 1e-4}), loc::FilterOutcome::gated);
  EXPECT_EQ(f.counters().rejected_by_all, 1u);
  EXPECT_GT(f.hypothesis(0).weight, w0);  // its S is the smaller
  // The validity: support (1 of 20 accepted) times the weight share.
  EXPECT_NEAR(f.validity(), 1.0 / 20.0 * f.hypothesis(0).weight, 1e-12);
}

TEST(MultiHypothesisFilter, CloseHypothesesMergeAndWeakOnesArePruned) {
  loc::MultiHypothesisFilter f;
  ASSERT_EQ(f.reset(estimate({1.0, 0.0, 0.0}, 0.1, 0.1), hal::Timestamp{}), loc::FilterOutcome::accepted);
  ASSERT_EQ(f.add(estimate({1.02, 0.0, 0.01}, 0.1, 0.1), hal::Timestamp{}), loc::FilterOutcome::accepted);
  ASSERT_EQ(f.add(estimate({-2.0, 1.0, 2.0}, 0.1, 0.1), hal::Timestamp{}), loc::FilterOutcome::accepted);
  loc::OdometryIncrement u;
  u.stamp = at_tick(1);
  u.covariance = {1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-6};
  ASSERT_EQ(f.predict(u), loc::FilterOutcome::accepted);
  // The first two are 0.02 m and 0.01 rad apart under a 0.14 m, 0.14 rad spread: one.
  EXPECT_EQ(f.hypotheses(), 2u);
  EXPECT_EQ(f.counters().merged, 1u);
  EXPECT_NEAR(std::max(f.hypothesis(0).weight, f.hypothesis(1).weight), 2.0 / 3.0, 1e-12);
  // Fixes near the first: the third falls below 1e-4 of the best and goes at the next predict.
  for (int i = 0; i < 3; ++i) {
    loc::PoseFixMeasurement fix{at_tick(1), {1.0, 0.0, 0.0}, {0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.01}};
    EXPECT_EQ(f.update(fix), loc::FilterOutcome::accepted);
  }
  u.stamp = at_tick(2);
  ASSERT_EQ(f.predict(u), loc::FilterOutcome::accepted);
  EXPECT_EQ(f.hypotheses(), 1u);
  EXPECT_EQ(f.counters().pruned, 1u);
  EXPECT_NEAR(f.estimate().pose.x_m, 1.0, 0.01);
  EXPECT_NEAR(f.validity(), 3.0 / 20.0, 1e-12);  // three accepted fixes, one hypothesis
}

// A fix captured five steps ago spawns a hypothesis at its capture time, brought up to now
// with the odometry since: the same as a FusingFilter started then and predicted through.
TEST(MultiHypothesisFilter, LateFixSpawnsAtItsCaptureTime) {
  loc::MultiHypothesisFilter f;
  f.start_unknown();
  EXPECT_EQ(f.health().state, hal::HealthState::failed);
  std::vector<loc::OdometryIncrement> steps;
  for (int i = 1; i <= 10; ++i) {
    loc::OdometryIncrement u;
    u.stamp = at_tick(i);
    u.dx_m = 0.01;
    u.dtheta_rad = 0.02;
    u.covariance = {1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-6};
    ASSERT_EQ(f.predict(u), loc::FilterOutcome::accepted);
    steps.push_back(u);
  }
  loc::PoseFix fix;
  fix.estimate = estimate({1.0, 1.0, 0.5}, 0.05, 0.05);
  fix.status = loc::FixStatus::ok;
  fix.stamp = at_tick(5);
  ASSERT_EQ(f.update(fix), loc::FilterOutcome::accepted);
  ASSERT_EQ(f.hypotheses(), 1u);
  loc::FusingFilter reference;
  ASSERT_EQ(reference.reset(fix.estimate, at_tick(5)), loc::FilterOutcome::accepted);
  for (int i = 5; i < 10; ++i) ASSERT_EQ(reference.predict(steps[static_cast<std::size_t>(i)]), loc::FilterOutcome::accepted);
  const loc::PoseEstimate e = f.estimate();
  EXPECT_NEAR(e.pose.x_m, reference.state()(0), 1e-12);
  EXPECT_NEAR(e.pose.y_m, reference.state()(1), 1e-12);
  EXPECT_NEAR(e.pose.theta_rad, reference.state()(2), 1e-12);
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(e.covariance[static_cast<std::size_t>(k)], reference.estimate().covariance[static_cast<std::size_t>(k)], 1e-15);
  // A fix older than the odometry kept cannot be brought up to now.
  f.start_unknown();
  for (int i = 1; i <= 40; ++i) {
    loc::OdometryIncrement u = steps[0];
    u.stamp = at_tick(100 + i);
    ASSERT_EQ(f.predict(u), loc::FilterOutcome::accepted);
  }
  fix.stamp = at_tick(105);
  EXPECT_EQ(f.update(fix), loc::FilterOutcome::too_old);
  EXPECT_EQ(f.counters().too_old, 1u);
  EXPECT_EQ(f.hypotheses(), 0u);
}

// At capacity, a fix nobody accepts takes the weakest hypothesis's place (never the best's).
TEST(MultiHypothesisFilter, AtCapacityTheWeakestIsReplaced) {
  loc::MultiHypothesisConfig c;
  c.max_hypotheses = 3;
  c.prune_ratio = 0.0;
  loc::MultiHypothesisFilter f(c);
  ASSERT_EQ(f.reset(estimate({0.0, 0.0, 0.0}, 0.05, 0.05), hal::Timestamp{}), loc::FilterOutcome::accepted);
  ASSERT_EQ(f.add(estimate({2.0, 0.0, 0.0}, 0.05, 0.05), hal::Timestamp{}), loc::FilterOutcome::accepted);
  ASSERT_EQ(f.add(estimate({-2.0, 0.0, 0.0}, 0.05, 0.05), hal::Timestamp{}), loc::FilterOutcome::accepted);
  const std::uint64_t first = f.hypothesis(0).id;
  // Evidence for the first (accepted by it only), a little for the second.
  ASSERT_EQ(f.update(loc::PoseFixMeasurement{hal::Timestamp{}, {0.0, 0.0, 0.0}, {0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.01}}),
            loc::FilterOutcome::accepted);
  ASSERT_EQ(f.update(loc::PoseFixMeasurement{hal::Timestamp{}, {1.8, 0.0, 0.0}, {0.04, 0, 0, 0, 0.04, 0, 0, 0, 0.04}}),
            loc::FilterOutcome::accepted);
  EXPECT_EQ(f.best_id(), first);
  ASSERT_EQ(f.update(loc::PoseFixMeasurement{hal::Timestamp{}, {0.0, 2.5, 1.0}, {0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.01}}),
            loc::FilterOutcome::accepted);
  EXPECT_EQ(f.hypotheses(), 3u);
  EXPECT_EQ(f.counters().replaced, 1u);
  bool second_kept = false, third_kept = false, new_kept = false;
  for (std::size_t i = 0; i < f.hypotheses(); ++i) {
    const double x = f.hypothesis(i).estimate.pose.x_m, y = f.hypothesis(i).estimate.pose.y_m;
    second_kept = second_kept || x > 1.0;
    third_kept = third_kept || x < -1.0;
    new_kept = new_kept || y > 2.0;
  }
  EXPECT_TRUE(second_kept);
  EXPECT_FALSE(third_kept);  // the weakest
  EXPECT_TRUE(new_kept);
  EXPECT_EQ(f.best_id(), first);
}

TEST(MultiHypothesisFilter, BadInputsAreRefusedAndCounted) {
  const auto refused = [](auto change) {
    loc::MultiHypothesisConfig c;
    change(c);
    EXPECT_THROW({ const loc::MultiHypothesisFilter bad(c); }, std::invalid_argument);
  };
  refused([](loc::MultiHypothesisConfig& c) { c.max_hypotheses = 0; });
  refused([](loc::MultiHypothesisConfig& c) { c.max_hypotheses = 13; });
  refused([](loc::MultiHypothesisConfig& c) { c.merge_chi2 = NAN; });
  refused([](loc::MultiHypothesisConfig& c) { c.prune_ratio = 1.0; });
  refused([](loc::MultiHypothesisConfig& c) { c.spawn_weight = 0.0; });
  refused([](loc::MultiHypothesisConfig& c) { c.validity_window = 33; });
  refused([](loc::MultiHypothesisConfig& c) { c.healthy_validity = -0.1; });
  refused([](loc::MultiHypothesisConfig& c) { c.centre_x_m = INFINITY; });
  refused([](loc::MultiHypothesisConfig& c) { c.filter.gate_chi2[1] = -1.0; });

  loc::MultiHypothesisFilter f;
  // Before any hypothesis: a good landmark is not_started, a bad one says why.
  EXPECT_EQ(f.update(loc::CompassMeasurement{hal::Timestamp{}, 0.1, 0.01}), loc::FilterOutcome::not_started);
  EXPECT_EQ(f.update(loc::CompassMeasurement{hal::Timestamp{}, INFINITY, 0.01}), loc::FilterOutcome::non_finite);
  EXPECT_EQ(f.update(loc::PoseFix{}), loc::FilterOutcome::invalid_fix);
  EXPECT_EQ(f.update(loc::PoseFixMeasurement{hal::Timestamp{}, {0, 0, 0}, {1, 0, 0, 0, -1, 0, 0, 0, 1}}),
            loc::FilterOutcome::bad_covariance);
  EXPECT_EQ(f.reset(estimate({NAN, 0, 0}, 0.1, 0.1), hal::Timestamp{}), loc::FilterOutcome::non_finite);
  EXPECT_EQ(f.hypotheses(), 0u);

  ASSERT_EQ(f.reset(estimate({0, 0, 0}, 0.1, 0.1), hal::Timestamp{}), loc::FilterOutcome::accepted);
  const loc::PoseEstimate before = f.estimate();
  loc::OdometryIncrement u;
  u.stamp = at_tick(1);
  u.dx_m = NAN;
  EXPECT_EQ(f.predict(u), loc::FilterOutcome::non_finite);
  u.dx_m = 5.0;
  EXPECT_EQ(f.predict(u), loc::FilterOutcome::implausible);
  u.dx_m = 0.01;
  u.covariance = {-1, 0, 0, 0, 0, 0, 0, 0, 0};
  EXPECT_EQ(f.predict(u), loc::FilterOutcome::bad_covariance);
  u.covariance = {};
  ASSERT_EQ(f.predict(u), loc::FilterOutcome::accepted);
  EXPECT_EQ(f.predict(u), loc::FilterOutcome::out_of_order);
  EXPECT_EQ(f.update(loc::BearingMeasurement{at_tick(1), 1.0, NAN, 0.1, 0.01}), loc::FilterOutcome::non_finite);
  EXPECT_EQ(f.update(loc::RangeBearingMeasurement{at_tick(1), 1.0, 1.0, 1.0, 0.1, {1, 2, 3, 4}}),
            loc::FilterOutcome::bad_covariance);
  loc::PoseFix failed = loc::invalid_fix(loc::FixMethod::sauro_least_squares, loc::FixStatus::parallel_bearings, at_tick(1));
  EXPECT_EQ(f.update(failed, loc::Symmetry::symmetric), loc::FilterOutcome::invalid_fix);
  EXPECT_EQ(f.hypotheses(), 1u);
  EXPECT_NEAR(f.estimate().pose.x_m, before.pose.x_m + 0.01, 1e-12);

  const auto& c = f.counters();
  EXPECT_EQ(c.not_started, 1u);
  EXPECT_EQ(c.non_finite, 4u);
  EXPECT_EQ(c.invalid_fix, 2u);
  EXPECT_EQ(c.bad_covariance, 3u);
  EXPECT_EQ(c.implausible, 1u);
  EXPECT_EQ(c.out_of_order, 1u);
  EXPECT_EQ(c.predictions, 1u);
  EXPECT_EQ(c.measurements, 0u);
}

// ---- in the simulated world ----

// Starts unknown: no hypothesis until the first fix; from then on the best hypothesis
// finds the robot and keeps it.
TEST(MultiHypothesisWorld, StartsUnknownAndConverges) {
  Rig rig(1, {0.0, -1.2, 0.0});
  loc::MultiHypothesisFilter f;
  f.start_unknown();
  int converged = -1, first_fix = -1;
  double worst = 0.0, validity_end = 0.0;
  for (int tick = 1; tick <= 1500; ++tick) {
    f.predict(rig.step());
    for (const auto& o : rig.due()) f.update(o.m);
    if (tick % 25 == 0) f.update(rig.compass());
    if (tick % 50 == 0) {
      const loc::PoseFix fix = rig.fix();
      if (fix.valid() && first_fix < 0) first_fix = tick;
      f.update(fix);
    }
    if (tick < 50) {
      EXPECT_EQ(f.hypotheses(), 0u);
      EXPECT_EQ(f.health().state, hal::HealthState::failed);
      EXPECT_EQ(f.validity(), 0.0);
    }
    const hal::Pose2 truth = rig.truth();
    const bool close = f.hypotheses() > 0 && position_error(f.estimate(), truth) < 0.15 &&
                       heading_error(f.estimate(), truth) < 0.3;
    if (!close) converged = -1;
    if (close && converged < 0) converged = tick;
    if (tick > 500) worst = std::max(worst, position_error(f.estimate(), truth));
    validity_end = f.validity();
  }
  std::printf("unknown start: first fix at %d ms, within 0.15 m / 0.3 rad from %d ms on; worst after 5 s %.3f m, "
              "validity %.2f, spawned %llu\n",
              first_fix * 10, converged * 10, worst, validity_end,
              static_cast<unsigned long long>(f.counters().spawned));
  EXPECT_EQ(first_fix, 50);
  ASSERT_GT(converged, 0);
  EXPECT_LE(converged, 100);  // within 0.5 s of the first fix
  EXPECT_LT(worst, 0.15);
  EXPECT_GT(validity_end, 0.7);
  EXPECT_EQ(f.health().state, hal::HealthState::ok);
  EXPECT_EQ(rig.wall_contacts(), 0u);
}

// Kidnapped at 8.2 s: the robot is carried 2 m away and turned. The multi-hypothesis filter
// gates the first fix after it out of its best hypothesis, spawns one there, and tracks
// the robot again; a FusingFilter fed the same inputs gates everything and stays lost.
TEST(MultiHypothesisWorld, RecoversFromAKidnappingThatLosesASingleFilter) {
  constexpr int kKidnapTick = 820;  // 8.2 s: the next fix comes 0.3 s later
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    Rig rig(seed, {0.0, -1.2, 0.0}, kKidnapTick / 100.0, {-1.5, 1.0, -kPi / 2});
    loc::MultiHypothesisFilter multi;
    loc::FusingFilter single;
    const auto start = estimate({0.0, -1.2, 0.0}, 0.05, 0.05);
    ASSERT_EQ(multi.reset(start, hal::Timestamp{}), loc::FilterOutcome::accepted);
    ASSERT_EQ(single.reset(start, hal::Timestamp{}), loc::FilterOutcome::accepted);
    int recovered = -1;
    double worst_before = 0.0, worst_after = 0.0, single_end = 0.0, lowest_validity = 1.0;
    for (int tick = 1; tick <= 2000; ++tick) {
      const loc::OdometryIncrement u = rig.step();
      multi.predict(u);
      single.predict(u);
      for (const auto& o : rig.due()) {
        multi.update(o.m);
        single.update(o.m);
      }
      if (tick % 25 == 0) {
        const auto c = rig.compass();
        multi.update(c);
        single.update(c);
      }
      if (tick % 50 == 0) {
        const loc::PoseFix fix = rig.fix();
        multi.update(fix);
        single.update(fix);
      }
      const hal::Pose2 truth = rig.truth();
      const double e = position_error(multi.estimate(), truth);
      if (tick < kKidnapTick) worst_before = std::max(worst_before, e);
      if (tick > kKidnapTick && tick < kKidnapTick + 30) lowest_validity = std::min(lowest_validity, multi.validity());
      if (tick > kKidnapTick) {
        const bool close = e < 0.3 && heading_error(multi.estimate(), truth) < 0.3;
        if (!close) recovered = -1;
        if (close && recovered < 0) recovered = tick;
      }
      if (recovered > 0) worst_after = std::max(worst_after, e);
      single_end = position_error(single.estimate(), truth);
    }
    const int fixes_to_recover = recovered / 50 - kKidnapTick / 50;  // fixes come at every 50th tick
    std::printf("seed %llu: kidnapped at 8.2 s; tracking again (0.3 m, 0.3 rad) after %d ms (%d fixes); worst before "
                "%.3f m, after %.3f m; validity before that fix down to %.2f; single filter %.2f m off at the end; "
                "spawned %llu, pruned %llu\n",
                static_cast<unsigned long long>(seed), (recovered - kKidnapTick) * 10, fixes_to_recover, worst_before,
                worst_after, lowest_validity, single_end, static_cast<unsigned long long>(multi.counters().spawned),
                static_cast<unsigned long long>(multi.counters().pruned));
    EXPECT_LT(worst_before, 0.2);
    ASSERT_GT(recovered, kKidnapTick);
    EXPECT_EQ(fixes_to_recover, 1);          // the first fix after the kidnapping
    EXPECT_LE(recovered - kKidnapTick, 80);  // 0.8 s: that fix comes 0.3 s after it
    EXPECT_LT(worst_after, 0.3);
    EXPECT_GT(single_end, 1.0);
    EXPECT_LT(lowest_validity, 0.8);  // the lost hypothesis's support fell while it gated everything
    EXPECT_EQ(multi.health().state, hal::HealthState::ok);
  }
}

// Symmetric fix, uncoloured poles: the filter keeps both halves (validity about 1/2,
// health degraded) until something tells them apart: a compass, or one coloured pole.
// The fix given is deliberately the wrong half's, so taking it at its word would fail.
void symmetric_run(bool by_compass) {
  Rig rig(3, {0.0, -1.2, 0.0});
  loc::MultiHypothesisFilter f;
  f.start_unknown();
  std::mt19937_64 coin(11);
  constexpr int kDistinguishFrom = 400;  // no distinguishing measurement before 4 s
  int first_distinguishing = -1, resolved = -1;
  for (int tick = 1; tick <= 1500; ++tick) {
    f.predict(rig.step());
    for (auto o : rig.due()) {
      // Poles 6 and 7 (the middle of the end lines) have colours in the coloured-pole run.
      const bool coloured = !by_compass && o.pole >= 6;
      if (coloured && tick < kDistinguishFrom) continue;
      if (!coloured && coin() % 2 == 0) {
        // Uncoloured: the caller cannot tell which twin it saw, and names either.
        o.m.landmark_x_m = -o.m.landmark_x_m;
        o.m.landmark_y_m = -o.m.landmark_y_m;
      }
      if (coloured && first_distinguishing < 0) first_distinguishing = tick;
      f.update(o.m, coloured ? loc::Symmetry::distinguishing : loc::Symmetry::symmetric);
    }
    if (tick % 50 == 0 && tick <= 100) {
      loc::PoseFix fix = rig.noisy_fix(0.05, 0.03);
      fix.estimate.pose = {-fix.estimate.pose.x_m, -fix.estimate.pose.y_m, hal::wrap_angle(fix.estimate.pose.theta_rad + kPi)};
      f.update(fix, loc::Symmetry::symmetric);
    }
    if (by_compass && tick >= kDistinguishFrom && tick % 25 == 0) {
      if (first_distinguishing < 0) first_distinguishing = tick;
      f.update(rig.compass());
    }
    const hal::Pose2 truth = rig.truth();
    if (tick > 100 && first_distinguishing < 0) {
      ASSERT_EQ(f.hypotheses(), 2u) << tick;
      const double a = f.hypothesis(0).weight;
      EXPECT_GT(a, 0.2) << tick;  // neither half wins on symmetric evidence
      EXPECT_LT(a, 0.8) << tick;
      EXPECT_LT(f.validity(), f.config().healthy_validity) << tick;
      EXPECT_EQ(f.health().state, hal::HealthState::degraded) << tick;
      for (std::size_t i = 0; i < 2; ++i) {
        const auto& e = f.hypothesis(i).estimate;
        const double d = std::min(position_error(e, truth), std::hypot(e.pose.x_m + truth.x_m, e.pose.y_m + truth.y_m));
        EXPECT_LT(d, 0.2) << tick;  // one on the robot, the other on its mirror
      }
    }
    if (first_distinguishing > 0) {
      const bool one_and_right = f.hypotheses() == 1 && position_error(f.estimate(), truth) < 0.2;
      if (!one_and_right) resolved = -1;
      if (one_and_right && resolved < 0) resolved = tick;
    }
  }
  std::printf("symmetric (%s): first distinguishing measurement at %d ms; one hypothesis, on the true half, %d ms "
              "later; validity %.2f\n",
              by_compass ? "compass" : "coloured pole", first_distinguishing * 10, (resolved - first_distinguishing) * 10,
              f.validity());
  ASSERT_GT(first_distinguishing, 0);
  ASSERT_GT(resolved, 0);
  EXPECT_LE(resolved - first_distinguishing, 100);
  EXPECT_GT(f.validity(), 0.6);
  EXPECT_EQ(f.health().state, hal::HealthState::ok);
}

TEST(MultiHypothesisWorld, SymmetricFixIsResolvedByTheCompass) { symmetric_run(true); }
TEST(MultiHypothesisWorld, SymmetricFixIsResolvedByAColouredPole) { symmetric_run(false); }

// The best hypothesis's NEES once converged (after 3 s), averaged over runs that start
// unknown, inside the 95% band of chi2(3N)/N. Each cycle's allocations are counted too.
TEST(MultiHypothesisWorld, BestHypothesisNeesInsideTheChiSquareBand) {
  constexpr int kRuns = 20;
  constexpr int kTicks = 1500;
  constexpr int kFrom = 300;
  std::vector<double> mean_nees(kTicks, 0.0);
  std::uint64_t allocations = 0;
  auto f = std::make_unique<loc::MultiHypothesisFilter>();
  for (int run = 0; run < kRuns; ++run) {
    Rig rig(100 + static_cast<std::uint64_t>(run), {0.0, -1.2, 0.0});
    f->start_unknown();
    for (int tick = 1; tick <= kTicks; ++tick) {
      const loc::OdometryIncrement u = rig.step();
      const auto seen = rig.due();
      const auto compass = rig.compass();
      const loc::PoseFix fix = tick % 50 == 0 ? rig.fix() : loc::PoseFix{};
      const std::uint64_t before = touchline::testing::heap_allocations();
      f->predict(u);
      for (const auto& o : seen) f->update(o.m);
      if (tick % 25 == 0) f->update(compass);
      if (tick % 50 == 0) f->update(fix);
      allocations += touchline::testing::heap_allocations() - before;
      if (tick >= kFrom) {
        ASSERT_GT(f->hypotheses(), 0u);
        mean_nees[static_cast<std::size_t>(tick - 1)] += loc::pose_nees(f->estimate(), rig.truth()) / kRuns;
      }
    }
  }
  const double lo = loc::chi2_quantile(0.025, 3 * kRuns) / kRuns;
  const double hi = loc::chi2_quantile(0.975, 3 * kRuns) / kRuns;
  int inside = 0, counted = 0;
  double average = 0.0;
  for (int i = kFrom; i < kTicks; ++i) {
    const double a = mean_nees[static_cast<std::size_t>(i)];
    inside += a >= lo && a <= hi;
    average += a;
    ++counted;
  }
  average /= counted;
  const double share = static_cast<double>(inside) / counted;
  std::printf("best hypothesis NEES: average %.3f, %.1f%% of instants inside [%.2f, %.2f]; spawned %llu, merged %llu, "
              "pruned %llu (last run)\n",
              average, 100.0 * share, lo, hi, static_cast<unsigned long long>(f->counters().spawned),
              static_cast<unsigned long long>(f->counters().merged), static_cast<unsigned long long>(f->counters().pruned));
  EXPECT_GT(average, lo);
  EXPECT_LT(average, hi);
  EXPECT_GT(share, 0.85);
  EXPECT_EQ(allocations, 0u);
}

// Twelve hypotheses, every cycle a predict and ten updates, kidnappings and spawns: no
// allocation after construction (2000 cycles; 200 in unoptimised builds).
TEST(MultiHypothesisFilter, NoAllocationPerCycle) {
#ifdef NDEBUG
  constexpr int kCycles = 2000;
#else
  constexpr int kCycles = 200;
#endif
  loc::MultiHypothesisConfig c;
  c.prune_ratio = 0.0;
  c.merge_chi2 = 0.0;
  auto f = std::make_unique<loc::MultiHypothesisFilter>(c);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const std::uint64_t before = touchline::testing::heap_allocations();
  f->start_unknown();
  for (int i = 0; i < 12; ++i) f->add(estimate({4 * u01(rng) - 2, 3 * u01(rng) - 1.5, kPi * (2 * u01(rng) - 1)}, 0.3, 0.3), {});
  for (int tick = 1; tick <= kCycles; ++tick) {
    loc::OdometryIncrement u;
    u.stamp = at_tick(tick);
    u.dx_m = 0.004;
    u.dtheta_rad = 0.003;
    u.covariance = {1e-6, 0, 0, 0, 1e-8, 0, 0, 0, 1e-6};
    f->predict(u);
    for (const auto& l : kPoles) {
      f->update(loc::RangeBearingMeasurement{at_tick(tick - static_cast<int>(rng() % 5)), l[0], l[1], 3 * u01(rng) + 0.5,
                                             kPi * (2 * u01(rng) - 1), {0.0025, 0, 0, 4e-4}},
                loc::Symmetry::symmetric);
    }
    f->update(loc::BearingMeasurement{u.stamp, 4.5, 0.0, u01(rng), 4e-4});
    f->update(loc::CompassMeasurement{u.stamp, u01(rng), 0.01});
    if (tick % 10 == 0) {
      loc::PoseFix fix;
      fix.estimate = estimate({4 * u01(rng) - 2, 3 * u01(rng) - 1.5, u01(rng)}, 0.05, 0.05);
      fix.status = loc::FixStatus::ok;
      fix.stamp = at_tick(tick - 3);
      f->update(fix, loc::Symmetry::symmetric);
    }
  }
  EXPECT_EQ(touchline::testing::heap_allocations() - before, 0u);
  EXPECT_EQ(f->hypotheses(), 12u);
  EXPECT_GT(f->counters().replaced, 10u);
}

// 10^5 random calls, a fifth of the values garbage (NaN, infinities, huge, zero, negative),
// with kidnap-like fixes, symmetric flags, resets and unknown starts: after every call the
// estimate is finite with theta in [-pi, pi], the weights add up to 1, the validity is in
// [0, 1] and no more than the capacity is held. Unoptimised builds (Debug, the sanitizers)
// make the first 10^4, within the test timeout.
#ifdef NDEBUG
constexpr int kRandomCalls = 100'000;
#else
constexpr int kRandomCalls = 10'000;
#endif

TEST(MultiHypothesisFilter, RandomInputsNeverBreakIt) {
  constexpr std::array<double, 9> kGarbage{NAN, INFINITY, -INFINITY, 1e300, -1e300, 0.0, -1.0, 1e-300,
                                           std::numeric_limits<double>::max()};
  auto f = std::make_unique<loc::MultiHypothesisFilter>();
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto value = [&](double good) { return u01(rng) < 0.2 ? kGarbage[rng() % kGarbage.size()] : good; };
  auto symmetry = [&] { return rng() % 2 == 0 ? loc::Symmetry::symmetric : loc::Symmetry::distinguishing; };
  std::uint64_t refused = 0;
  f->start_unknown();
  for (int tick = 1; tick <= kRandomCalls; ++tick) {
    const hal::Timestamp now = at_tick(tick - static_cast<int>(rng() % 3));
    switch (rng() % 8) {
      case 0: {
        loc::OdometryIncrement u;
        u.stamp = now;
        u.dx_m = value(0.01 * u01(rng));
        u.dtheta_rad = value(0.02 * (u01(rng) - 0.5));
        u.covariance = {value(1e-6), 0, 0, 0, value(1e-6), 0, 0, 0, value(1e-6)};
        refused += f->predict(u) != loc::FilterOutcome::accepted;
        break;
      }
      case 1:
      case 2: {
        const auto& l = kPoles[rng() % kPoles.size()];
        refused += f->update(loc::RangeBearingMeasurement{now, value(l[0]), l[1], value(4 * u01(rng)),
                                                          value(kPi * (2 * u01(rng) - 1)), {value(0.0025), 0, 0, value(4e-4)}},
                             symmetry()) != loc::FilterOutcome::accepted;
        break;
      }
      case 3: {
        const auto& l = kPoles[rng() % kPoles.size()];
        refused += f->update(loc::BearingMeasurement{now, l[0], value(l[1]), value(u01(rng)), value(4e-4)}, symmetry()) !=
                   loc::FilterOutcome::accepted;
        break;
      }
      case 4:
        refused += f->update(loc::CompassMeasurement{now, value(kPi * (2 * u01(rng) - 1)), value(0.0025)}) !=
                   loc::FilterOutcome::accepted;
        break;
      case 5:
      case 6: {
        loc::PoseFix fix;
        fix.estimate = estimate({value(9 * u01(rng) - 4.5), value(6 * u01(rng) - 3), value(kPi * (2 * u01(rng) - 1))}, 0.05, 0.05);
        fix.estimate.covariance[4] = value(fix.estimate.covariance[4]);
        fix.estimate.covariance[1] = fix.estimate.covariance[3] = rng() % 50 == 0 ? 1.0 : 0.0;  // impossible correlation
        fix.status = rng() % 10 == 0 ? loc::FixStatus::not_converged : loc::FixStatus::ok;
        fix.stamp = rng() % 100 == 0 ? at_tick(tick - 1000) : now;
        refused += f->update(fix, symmetry()) != loc::FilterOutcome::accepted;
        break;
      }
      default:
        if (rng() % 500 == 0) f->start_unknown();
        if (rng() % 500 == 0) f->reset(estimate({value(0.0), 0.0, 0.0}, 0.1, 0.1), now, symmetry());
        break;
    }
    ASSERT_LE(f->hypotheses(), loc::MultiHypothesisFilter::kMaxHypotheses);
    const double v = f->validity();
    ASSERT_TRUE(v >= 0.0 && v <= 1.0) << tick;
    if (f->hypotheses() == 0) continue;
    const loc::PoseEstimate e = f->estimate();
    ASSERT_TRUE(std::isfinite(e.pose.x_m) && std::isfinite(e.pose.y_m)) << tick;
    ASSERT_TRUE(e.pose.theta_rad >= -kPi && e.pose.theta_rad <= kPi) << tick;
    for (double c : e.covariance) ASSERT_TRUE(std::isfinite(c)) << tick;
    double total = 0.0;
    for (std::size_t i = 0; i < f->hypotheses(); ++i) total += f->hypothesis(i).weight;
    ASSERT_NEAR(total, 1.0, 1e-9) << tick;
  }
  const auto& c = f->counters();
  std::printf("random inputs: refused or gated %llu; non-finite %llu, bad covariance %llu, implausible %llu, "
              "out of order %llu, invalid fix %llu, too old %llu; spawned %llu, merged %llu, pruned %llu\n",
              static_cast<unsigned long long>(refused), static_cast<unsigned long long>(c.non_finite),
              static_cast<unsigned long long>(c.bad_covariance), static_cast<unsigned long long>(c.implausible),
              static_cast<unsigned long long>(c.out_of_order), static_cast<unsigned long long>(c.invalid_fix),
              static_cast<unsigned long long>(c.too_old), static_cast<unsigned long long>(c.spawned),
              static_cast<unsigned long long>(c.merged), static_cast<unsigned long long>(c.pruned));
  constexpr std::uint64_t kOften = kRandomCalls / 1000;  // 100 in 10^5
  EXPECT_GT(c.non_finite, kOften);
  EXPECT_GT(c.bad_covariance, kOften);
  EXPECT_GT(c.implausible, kOften);
  EXPECT_GT(c.out_of_order, kOften);
  EXPECT_GT(c.invalid_fix, kOften);
  EXPECT_GT(c.too_old, kOften / 10);
  EXPECT_GT(c.merged, kOften);
  EXPECT_GT(c.pruned, kOften);
}

// Spread over the field instead of waiting for a fix: twelve hypotheses on a 4 x 3 grid
// (2.25 m by 2 m apart, 0.5 m standard deviation, far enough apart not to merge), heading
// unknown (pi), then only the front camera's landmarks and the compass. Five starts round
// the circle: the hypotheses near the robot take the landmarks and the compass, the others
// gate them, merge into the winners or are pruned; one is left, on the robot.
TEST(MultiHypothesisWorld, SpreadOverTheFieldConvergesWithoutAFix) {
  for (int k = 0; k < 5; ++k) {
    const double phi = 2 * kPi * k / 5;
    const hal::Pose2 start{1.2 * std::sin(phi), -1.2 * std::cos(phi), hal::wrap_angle(phi)};
    Rig rig(static_cast<std::uint64_t>(10 + k), start);
    loc::MultiHypothesisFilter f;
    f.start_unknown();
    for (double x : {-3.375, -1.125, 1.125, 3.375}) {
      for (double y : {-2.0, 0.0, 2.0}) ASSERT_EQ(f.add(estimate({x, y, 0.0}, 0.5, kPi), {}), loc::FilterOutcome::accepted);
    }
    ASSERT_EQ(f.hypotheses(), 12u);
    int converged = -1;
    for (int tick = 1; tick <= 1500; ++tick) {
      f.predict(rig.step());
      for (const auto& o : rig.due()) f.update(o.m);
      if (tick % 25 == 0) f.update(rig.compass());
      const hal::Pose2 truth = rig.truth();
      const bool close = position_error(f.estimate(), truth) < 0.15 && heading_error(f.estimate(), truth) < 0.3;
      if (!close) converged = -1;
      if (close && converged < 0) converged = tick;
    }
    std::printf("spread start at (%.2f, %.2f, %.2f): within 0.15 m / 0.3 rad from %d ms on; %zu left, merged %llu, "
                "pruned %llu, validity %.2f\n",
                start.x_m, start.y_m, start.theta_rad, converged * 10, f.hypotheses(),
                static_cast<unsigned long long>(f.counters().merged), static_cast<unsigned long long>(f.counters().pruned),
                f.validity());
    ASSERT_GT(converged, 0);
    EXPECT_LE(converged, 500);  // 5 s, and from then on within 0.15 m to the end (15 s)
    EXPECT_EQ(f.hypotheses(), 1u);
    EXPECT_GT(f.validity(), 0.6);
  }
}
