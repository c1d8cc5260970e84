// Consistency of the fusing filter: over many noisy runs, the normalised estimation error
// squared (NEES, e^T P^-1 e for the error e of the pose) averages 3, the state's
// dimension, when the covariance tells the truth about the error.
//
// Each run drives a differential-drive robot on a 9 x 6 m field with eight landmarks.
// Its wheels slip by the Ball Blaster model (paper 004, section 5.1: each wheel's travel
// off by a Gaussian of variance k |ds|), which is also what WheelOdometry reports as the
// increment's covariance; the robot sees the landmarks within 4 m and 60 degrees of its
// heading every 100 ms (range and bearing), a bearing-only landmark now and then, and a
// compass; a third of the observations arrive 30 to 150 ms late.
//
// With N runs the run-averaged NEES at one instant is chi-square with 3N degrees of
// freedom, divided by N: it lies in the 95% band [chi2(0.025, 3N), chi2(0.975, 3N)] / N at
// about 95% of instants (fewer if the filter is overconfident, or more, at a lower
// average, if it is too timid).

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "sim_fixtures.hpp"
#include "touchline/localization/fusing_filter.hpp"
#include "touchline/localization/geometry.hpp"
#include "touchline/localization/wheel_odometry.hpp"
#include "touchline/mocks/percept_oracle.hpp"
#include "touchline/mocks/sim_world.hpp"

namespace hal = touchline::hal;
namespace loc = touchline::localization;

namespace {

namespace mocks = touchline::mocks;
namespace field = touchline::field;

constexpr std::array<std::array<double, 2>, 8> kLandmarks{{
    {4.5, 3.0}, {4.5, -3.0}, {-4.5, 3.0}, {-4.5, -3.0}, {0.0, 3.0}, {0.0, -3.0}, {4.5, 0.0}, {-4.5, 0.0}}};

struct Late {
  std::int64_t due_ns;
  loc::RangeBearingMeasurement m;
};

hal::Pose2 mid_step(const hal::Pose2& p, double ds, double dtheta) {
  const double h = p.theta_rad + dtheta / 2;
  return {p.x_m + ds * std::cos(h), p.y_m + ds * std::sin(h), hal::wrap_angle(p.theta_rad + dtheta)};
}

double nees(const loc::FusingFilter& f, const hal::Pose2& truth) {
  const Eigen::Vector3d e(f.state()(0) - truth.x_m, f.state()(1) - truth.y_m,
                          hal::wrap_angle(f.state()(2) - truth.theta_rad));
  return e.dot(f.covariance().llt().solve(e));
}

}  // namespace

TEST(FusingFilterConsistency, NeesStaysInsideTheChiSquareBand) {
  constexpr int kRuns = 50;
  constexpr int kSteps = 1500;   // 10 ms each: 15 s
  constexpr double kBase = 0.15;
  constexpr double kK = 0.0005;  // WheelOdometry's default, m
  constexpr double kRangeStd = 0.05, kBearingStd = 0.02, kCompassStd = 0.05;
  std::vector<double> mean_nees(kSteps, 0.0);
  std::uint64_t gated = 0, accepted = 0, late = 0;

  for (int run = 0; run < kRuns; ++run) {
    std::mt19937_64 rng(1000 + static_cast<std::uint64_t>(run));
    std::normal_distribution<double> n01(0.0, 1.0);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    hal::Pose2 truth{-3.0 + 6.0 * u01(rng), -2.0 + 4.0 * u01(rng), std::numbers::pi * (2.0 * u01(rng) - 1.0)};
    const double s0 = 0.2, st = 0.1;
    loc::PoseEstimate start;
    start.pose = {truth.x_m + s0 * n01(rng), truth.y_m + s0 * n01(rng), truth.theta_rad + st * n01(rng)};
    start.covariance = {s0 * s0, 0, 0, 0, s0 * s0, 0, 0, 0, st * st};
    loc::FusingFilter filter;
    ASSERT_EQ(filter.reset(start, hal::Timestamp{}), loc::FilterOutcome::accepted);
    std::vector<Late> queue;
    double v = 0.4, w = 0.0;
    for (int i = 1; i <= kSteps; ++i) {
      const std::int64_t now = 10'000'000LL * i;
      // Wander: change the turn rate now and then; turn back from the walls.
      if (i % 50 == 0) w = 1.5 * (2.0 * u01(rng) - 1.0);
      if (std::abs(truth.x_m) > 3.5 || std::abs(truth.y_m) > 2.2) {
        const double inward = std::atan2(-truth.y_m, -truth.x_m);
        w = 2.0 * hal::wrap_angle(inward - truth.theta_rad);
      }
      const double ds_l = (v - w * kBase / 2) * 0.01, ds_r = (v + w * kBase / 2) * 0.01;
      // The wheels' true travel, slipped by the report's model; the encoders read ds_l, ds_r.
      const double true_l = ds_l + std::sqrt(kK * std::abs(ds_l)) * n01(rng);
      const double true_r = ds_r + std::sqrt(kK * std::abs(ds_r)) * n01(rng);
      truth = mid_step(truth, (true_l + true_r) / 2, (true_r - true_l) / kBase);
      loc::OdometryIncrement inc;
      inc.stamp = hal::Timestamp::from_ns(now);
      inc.dx_m = (ds_l + ds_r) / 2;
      inc.dtheta_rad = (ds_r - ds_l) / kBase;
      // A Sigma A^T for A = [1/2 1/2; 0 0; -1/b 1/b], Sigma = diag(k |ds_l|, k |ds_r|).
      const double vl = kK * std::abs(ds_l), vr = kK * std::abs(ds_r);
      inc.covariance = {(vl + vr) / 4, 0, (vr - vl) / (2 * kBase), 0, 0, 0, (vr - vl) / (2 * kBase), 0,
                        (vl + vr) / (kBase * kBase)};
      ASSERT_EQ(filter.predict(inc), loc::FilterOutcome::accepted);

      if (i % 10 == 0) {
        for (const auto& l : kLandmarks) {
          const double dx = l[0] - truth.x_m, dy = l[1] - truth.y_m;
          const double range = std::hypot(dx, dy);
          const double bearing = hal::wrap_angle(std::atan2(dy, dx) - truth.theta_rad);
          if (range > 4.0 || std::abs(bearing) > std::numbers::pi / 6) continue;
          loc::RangeBearingMeasurement m;
          m.stamp = hal::Timestamp::from_ns(now);
          m.landmark_x_m = l[0];
          m.landmark_y_m = l[1];
          m.range_m = range + kRangeStd * n01(rng);
          m.bearing_rad = hal::wrap_angle(bearing + kBearingStd * n01(rng));
          m.covariance = {kRangeStd * kRangeStd, 0, 0, kBearingStd * kBearingStd};
          if (u01(rng) < 1.0 / 3.0) {
            queue.push_back({now + 10'000'000LL * (3 + static_cast<std::int64_t>(u01(rng) * 12)), m});
          } else if (u01(rng) < 0.2) {
            filter.update(loc::BearingMeasurement{m.stamp, l[0], l[1], m.bearing_rad, kBearingStd * kBearingStd});
          } else {
            filter.update(m);
          }
        }
      }
      if (i % 25 == 0) {
        filter.update(loc::CompassMeasurement{hal::Timestamp::from_ns(now),
                                              hal::wrap_angle(truth.theta_rad + kCompassStd * n01(rng)),
                                              kCompassStd * kCompassStd});
      }
      for (auto it = queue.begin(); it != queue.end();) {
        if (it->due_ns <= now) {
          filter.update(it->m);
          it = queue.erase(it);
        } else {
          ++it;
        }
      }
      mean_nees[static_cast<std::size_t>(i - 1)] += nees(filter, truth) / kRuns;
    }
    gated += filter.counters().gated;
    accepted += filter.counters().accepted;
    late += filter.counters().late;
  }

  const double lo = loc::chi2_quantile(0.025, 3 * kRuns) / kRuns;
  const double hi = loc::chi2_quantile(0.975, 3 * kRuns) / kRuns;
  // Leave out the first second, while the start's uncertainty is being replaced.
  int inside = 0, counted = 0;
  double average = 0.0;
  for (int i = 100; i < kSteps; ++i) {
    const double a = mean_nees[static_cast<std::size_t>(i)];
    inside += a >= lo && a <= hi;
    average += a;
    ++counted;
  }
  average /= counted;
  const double share = static_cast<double>(inside) / counted;
  RecordProperty("average_nees", std::to_string(average));
  RecordProperty("share_inside_95", std::to_string(share));
  std::printf("NEES: average %.3f, %.1f%% of instants inside [%.2f, %.2f]; accepted %llu, gated %llu, late %llu\n",
              average, 100.0 * share, lo, hi, static_cast<unsigned long long>(accepted),
              static_cast<unsigned long long>(gated), static_cast<unsigned long long>(late));
  EXPECT_GT(average, lo);
  EXPECT_LT(average, hi);
  EXPECT_NEAR(average, 3.0, 0.3);
  EXPECT_GT(share, 0.85);
  EXPECT_GT(late, 1000u);
  EXPECT_LT(static_cast<double>(gated), 0.01 * static_cast<double>(accepted));
}

// The same on the simulated world: its wheels slip by the same model (and only by it:
// no wandering slip, no radius error, which the odometry's covariance does not describe),
// the encoders are whole counts read from the world's wheel angles, WheelOdometry turns
// them into increments, and the percept oracle sees eight poles with its own noise (5% of
// the range, 0.02 rad), recognition rate 0.9 and 2% false positives. Observations arrive
// 60 ms after their capture, as a camera frame does. The robot drives a figure of two
// circles round the field's centre.
TEST(FusingFilterConsistency, NeesOnThePerceptOracleStaysInsideTheBand) {
  constexpr int kRuns = 30;
  constexpr int kTicks = 2000;  // 10 ms each: 20 s
  constexpr std::int64_t kLatencyTicks = 6;
  std::vector<double> mean_nees(kTicks, 0.0);
  std::uint64_t accepted = 0, gated = 0, late = 0, observed = 0;
  double worst_error_m = 0.0;

  field::Field poles;
  poles.length_m = 9.0;
  poles.width_m = 6.0;
  for (const auto& l : kLandmarks) {
    field::Pole pole;
    pole.position = {l[0], l[1]};
    pole.segments = {field::Rgb{}};
    poles.poles.push_back(pole);
  }

  for (int run = 0; run < kRuns; ++run) {
    mocks::SimWorldConfig wc = touchline::testing::quiet_world(9.0, 6.0);
    wc.robot.slip_k_m = 0.0005;
    wc.robot.motor_time_constant_s = 0.05;
    wc.seed = 500 + static_cast<std::uint64_t>(run);
    wc.robot.start = {0.0, -1.2, 0.0};
    mocks::SimWorld world(wc);
    mocks::PerceptOracleConfig oc;
    oc.use_head = false;
    oc.max_range_m = 5.0;
    oc.false_positive_rate = 0.02;
    mocks::PerceptOracle oracle(world, poles, oc, 900 + static_cast<std::uint64_t>(run));

    const hal::WheelGeometry& g = wc.robot.wheels;
    loc::WheelOdometry odometry({g, 0.0005});
    std::mt19937_64 rng(77 + static_cast<std::uint64_t>(run));
    std::normal_distribution<double> n01(0.0, 1.0);
    const double s0 = 0.1, st = 0.05;
    loc::PoseEstimate start;
    start.pose = {wc.robot.start.x_m + s0 * n01(rng), wc.robot.start.y_m + s0 * n01(rng),
                  wc.robot.start.theta_rad + st * n01(rng)};
    start.covariance = {s0 * s0, 0, 0, 0, s0 * s0, 0, 0, 0, st * st};
    loc::FusingFilter filter;
    ASSERT_EQ(filter.reset(start, hal::Timestamp{}), loc::FilterOutcome::accepted);
    odometry.reset(start);

    auto encoders = [&](hal::Timestamp t) {
      const auto s = world.state_at(t);
      hal::EncoderSample e;
      e.stamp = t;
      for (std::size_t w = 0; w < 2; ++w) {
        e.counts[w] = static_cast<std::int64_t>(std::floor(s.wheel_angle_rad[w] / (2 * std::numbers::pi) * g.counts_per_revolution));
      }
      return e;
    };
    odometry.update(encoders(hal::Timestamp{}));
    struct Pending {
      int due;
      field::LandmarkObservation o;
    };
    std::vector<Pending> queue;
    std::array<field::LandmarkObservation, 16> seen{};
    for (int tick = 1; tick <= kTicks; ++tick) {
      const hal::Timestamp now = hal::Timestamp::from_ns(10'000'000LL * tick);
      // Two circles of 1.2 m radius at 0.4 m/s, one each way (a figure eight).
      const double v = 0.4, w = (tick / 1885) % 2 == 0 ? v / 1.2 : -v / 1.2;
      const double left = (v - w * g.wheel_base_m / 2) / g.wheel_radius_m;
      const double right = (v + w * g.wheel_base_m / 2) / g.wheel_radius_m;
      world.command_wheel_speeds(now - std::chrono::milliseconds(10), left, right);
      world.advance_to(now);
      odometry.update(encoders(now));
      ASSERT_EQ(filter.predict(odometry.last_increment()), loc::FilterOutcome::accepted);
      if (tick % 5 == 0) {  // 20 frames a second
        const std::size_t n = oracle.observe(now, seen);
        for (std::size_t i = 0; i < n; ++i) queue.push_back({tick + static_cast<int>(kLatencyTicks), seen[i]});
      }
      for (auto it = queue.begin(); it != queue.end();) {
        if (it->due > tick) {
          ++it;
          continue;
        }
        const field::LandmarkObservation& o = it->o;
        const auto p = oracle.position(o.kind, o.index);
        loc::RangeBearingMeasurement m;
        m.stamp = o.stamp;
        m.landmark_x_m = p[0];
        m.landmark_y_m = p[1];
        m.range_m = o.range_m;
        m.bearing_rad = o.bearing_rad;
        m.covariance = {o.range_std_m * o.range_std_m, 0, 0, o.bearing_std_rad * o.bearing_std_rad};
        filter.update(m);
        ++observed;
        it = queue.erase(it);
      }
      const hal::Pose2 truth = world.state_at(now).pose;
      mean_nees[static_cast<std::size_t>(tick - 1)] += nees(filter, truth) / kRuns;
      if (tick > 200) {
        worst_error_m = std::max(worst_error_m, std::hypot(filter.state()(0) - truth.x_m, filter.state()(1) - truth.y_m));
      }
    }
    ASSERT_EQ(world.wall_contacts(), 0u);
    accepted += filter.counters().accepted;
    gated += filter.counters().gated;
    late += filter.counters().late;
  }

  const double lo = loc::chi2_quantile(0.025, 3 * kRuns) / kRuns;
  const double hi = loc::chi2_quantile(0.975, 3 * kRuns) / kRuns;
  int inside = 0, counted = 0;
  double average = 0.0;
  for (int i = 200; i < kTicks; ++i) {
    const double a = mean_nees[static_cast<std::size_t>(i)];
    inside += a >= lo && a <= hi;
    average += a;
    ++counted;
  }
  average /= counted;
  const double share = static_cast<double>(inside) / counted;
  RecordProperty("average_nees", std::to_string(average));
  RecordProperty("share_inside_95", std::to_string(share));
  std::printf("oracle NEES: average %.3f, %.1f%% of instants inside [%.2f, %.2f]; observed %llu, accepted %llu, "
              "gated %llu, late %llu; worst position error %.3f m\n",
              average, 100.0 * share, lo, hi, static_cast<unsigned long long>(observed),
              static_cast<unsigned long long>(accepted), static_cast<unsigned long long>(gated),
              static_cast<unsigned long long>(late), worst_error_m);
  EXPECT_GT(average, lo);
  EXPECT_LT(average, hi);
  EXPECT_GT(share, 0.85);
  EXPECT_EQ(late, observed);  // every observation came 60 ms late
  EXPECT_GT(gated, 0u);       // the false positives
  EXPECT_LT(worst_error_m, 0.3);
}
