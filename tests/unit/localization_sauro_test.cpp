// SAURO self-location (paper 002): compass plus visual angles. Exact geometry in the
// paper's lab and in random layouts, degenerate geometry, and noisy bearings from the
// percept oracle whose errors must match the covariance.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <iostream>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "heap_counter.hpp"
#include "sim_fixtures.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/localization/geometry.hpp"
#include "touchline/localization/sauro.hpp"
#include "touchline/mocks/percept_oracle.hpp"

namespace hal = touchline::hal;
namespace loc = touchline::localization;
namespace field = touchline::field;
namespace mocks = touchline::mocks;

namespace {
constexpr double kMm = 0.001;
constexpr double kTenthDeg = 0.1 * std::numbers::pi / 180.0;
const hal::Timestamp kStamp = hal::Timestamp::from_seconds(12.5);

field::Field sauro_lab() { return touchline::boards::load_field(std::string(TOUCHLINE_SOURCE_DIR) + "/boards/fields/sauro-lab.toml"); }

std::vector<Eigen::Vector2d> beacons(const field::Field& f) {
  std::vector<Eigen::Vector2d> out;
  for (const auto& b : f.beacons) out.emplace_back(b.position[0], b.position[1]);
  return out;
}

// The exact bearing of `landmark` from `pose`, in the robot's frame.
loc::LandmarkBearing seen_from(const hal::Pose2& pose, const Eigen::Vector2d& landmark, double std_rad = 0.01) {
  loc::LandmarkBearing b;
  b.landmark = landmark;
  b.bearing_rad = hal::wrap_angle(std::atan2(landmark.y() - pose.y_m, landmark.x() - pose.x_m) - pose.theta_rad);
  b.std_rad = std_rad;
  return b;
}

void expect_pose(const loc::PoseFix& f, const hal::Pose2& truth, const std::string& what) {
  ASSERT_TRUE(f.valid()) << what << ": " << loc::describe(f.status);
  EXPECT_NEAR(f.estimate.pose.x_m, truth.x_m, kMm) << what;
  EXPECT_NEAR(f.estimate.pose.y_m, truth.y_m, kMm) << what;
  EXPECT_NEAR(hal::wrap_angle(f.estimate.pose.theta_rad - truth.theta_rad), 0.0, kTenthDeg) << what;
  EXPECT_EQ(f.stamp, kStamp);
  EXPECT_TRUE(loc::is_covariance(loc::covariance_matrix(f.estimate))) << what;
}

// An invalid fix says why and carries no NaN.
void expect_invalid(const loc::PoseFix& f, loc::FixStatus why, const std::string& what) {
  EXPECT_FALSE(f.valid()) << what;
  EXPECT_EQ(f.status, why) << what << ": got " << loc::describe(f.status);
  EXPECT_TRUE(std::isfinite(f.estimate.pose.x_m) && std::isfinite(f.estimate.pose.y_m) &&
              std::isfinite(f.estimate.pose.theta_rad))
      << what;
}

// Is the sum of N NEES values (each chi-square with `dof`) inside the two-sided 99.9%
// band of a chi-square with N dof degrees of freedom?
void expect_consistent(double nees_sum, int trials, int dof, const std::string& what) {
  const double lo = loc::chi2_quantile(0.0005, trials * dof);
  const double hi = loc::chi2_quantile(0.9995, trials * dof);
  std::cout << what << ": mean NEES " << nees_sum / trials << " (" << dof << " dof; 99.9% band "
            << lo / trials << " .. " << hi / trials << ", " << trials << " trials)\n";
  EXPECT_GT(nees_sum, lo) << what << ": the covariance is too pessimistic";
  EXPECT_LT(nees_sum, hi) << what << ": the covariance is too optimistic";
}
}  // namespace

TEST(Sauro, ExactInTheLab) {
  // Random poses in the paper's room (x -5..5, y -3..3, the LEDs on the wall at x = 4.99),
  // at least 0.5 m from the walls.
  const auto lab = beacons(sauro_lab());
  ASSERT_EQ(lab.size(), 3u);
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> ux(-4.5, 4.4), uy(-2.5, 2.5), ut(-std::numbers::pi, std::numbers::pi);
  for (int i = 0; i < 500; ++i) {
    const hal::Pose2 truth{ux(rng), uy(rng), ut(rng)};
    const std::array<loc::LandmarkBearing, 3> seen{seen_from(truth, lab[0]), seen_from(truth, lab[1]),
                                                   seen_from(truth, lab[2])};
    const loc::CompassReading compass{truth.theta_rad, 0.01};
    const std::string what = "pose " + std::to_string(i);
    expect_pose(loc::sauro_two_landmarks(seen[0], seen[1], compass, kStamp), truth, what + " L1 L2");
    expect_pose(loc::sauro_two_landmarks(seen[1], seen[2], compass, kStamp), truth, what + " L2 L3");
    const auto tri = loc::sauro_three_landmarks(seen, compass, kStamp);
    expect_pose(tri.fix, truth, what + " three");
    EXPECT_LT(tri.semi_axis_x_m, 1e-6);  // the three pairwise fixes coincide
    EXPECT_LT(tri.semi_axis_y_m, 1e-6);
    expect_pose(loc::sauro_least_squares(seen, compass, kStamp), truth, what + " least squares");
  }
}

TEST(Sauro, AtThePapersStops) {
  // Table 1's eight real locations (mm, the paper's Xw, Zw), in the field's frame
  // (x = Xw - 2.224 m, y = -Zw - 3.000 m; boards/fields/sauro-lab.toml), the robot facing
  // the middle LED. Exact bearings give the stop back; with 0.3 degree bearings and a 1
  // degree compass the least-squares standard deviation grows with the distance to the
  // LEDs, as the paper observes (sec. 4: "the nearer landmarks, the less the error").
  const auto lab = beacons(sauro_lab());
  const std::array<std::array<double, 2>, 8> table1{{{-1821.94, -1407.02}, {-980.62, -3237.75}, {820.69, -1673.60},
                                                     {1488.13, -2000.12}, {1493.37, -3356.80}, {3051.68, -2097.77},
                                                     {4049.47, -3665.40}, {4581.36, -4811.84}}};
  // Table 1's "landmark distances" row: the field file's L2 is where they meet.
  const std::array<double, 8> distances{9163, 8200, 6515, 5800, 5736, 4244, 3249, 3236};
  std::array<double, 8> sigma{};
  for (std::size_t i = 0; i < table1.size(); ++i) {
    const double x = table1[i][0] / 1000.0 - 2.224;
    const double y = -table1[i][1] / 1000.0 - 3.000;
    EXPECT_NEAR((lab[1] - Eigen::Vector2d(x, y)).norm(), distances[i] / 1000.0, 0.001) << "stop " << i + 1;
    const hal::Pose2 truth{x, y, std::atan2(lab[1].y() - y, lab[1].x() - x)};
    const double bearing_std = 0.3 * std::numbers::pi / 180.0;
    const std::array<loc::LandmarkBearing, 3> seen{seen_from(truth, lab[0], bearing_std), seen_from(truth, lab[1], bearing_std),
                                                   seen_from(truth, lab[2], bearing_std)};
    const loc::CompassReading compass{truth.theta_rad, std::numbers::pi / 180.0};
    const auto f = loc::sauro_least_squares(seen, compass, kStamp);
    expect_pose(f, truth, "stop " + std::to_string(i + 1));
    expect_pose(loc::sauro_three_landmarks(seen, compass, kStamp).fix, truth, "stop " + std::to_string(i + 1) + " three");
    sigma[i] = std::sqrt(f.estimate.cov(0, 0) + f.estimate.cov(1, 1));
    std::cout << "stop " << i + 1 << ": " << (lab[1] - Eigen::Vector2d(x, y)).norm() << " m from L2, position std "
              << sigma[i] << " m\n";
  }
  EXPECT_GT(sigma[0], 2.0 * sigma[7]);  // 9.2 m from the LEDs against 3.2 m
}

TEST(Sauro, ExactInRandomLayouts) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-5.0, 5.0), ut(-std::numbers::pi, std::numbers::pi);
  std::uniform_int_distribution<int> count(2, 8);
  int fixes = 0;
  for (int i = 0; i < 2000; ++i) {
    const hal::Pose2 truth{u(rng), u(rng), ut(rng)};
    std::vector<loc::LandmarkBearing> seen;
    const int n = count(rng);
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector2d l(u(rng), u(rng));
      if ((l - Eigen::Vector2d(truth.x_m, truth.y_m)).norm() < 0.3) continue;
      seen.push_back(seen_from(truth, l, 0.005 + 0.01 * (k % 3)));
    }
    if (seen.size() < 2) continue;
    const loc::CompassReading compass{truth.theta_rad, 0.02};
    const auto f = loc::sauro_least_squares(seen, compass, kStamp);
    if (f.status == loc::FixStatus::parallel_bearings) continue;  // the rare collinear draw
    expect_pose(f, truth, "layout " + std::to_string(i));
    EXPECT_EQ(f.landmarks, seen.size());
    ++fixes;
    // A well-separated pair gives the same point on its own.
    if (std::abs(std::sin(seen[0].bearing_rad - seen[1].bearing_rad)) > 0.1) {
      expect_pose(loc::sauro_two_landmarks(seen[0], seen[1], compass, kStamp), truth, "pair " + std::to_string(i));
    }
  }
  EXPECT_GT(fixes, 1950);
}

TEST(Sauro, BearingFromTheImage) {
  // Eq. (4): a landmark 100 px right of the principal point at f = 500 px is atan(0.2)
  // clockwise of the optical axis; eq. (6): the head's pan adds.
  EXPECT_NEAR(loc::bearing_from_image(100.0, 500.0, 0.0), -std::atan(0.2), 1e-15);
  EXPECT_NEAR(loc::bearing_from_image(-100.0, 500.0, 0.5), 0.5 + std::atan(0.2), 1e-15);
  EXPECT_NEAR(loc::bearing_from_image(0.0, 500.0, std::numbers::pi), std::numbers::pi, 1e-15);
}

TEST(Sauro, TheTrianglesEllipseAroundThreeFixes) {
  // Perturb one bearing so the three pairwise fixes spread: the rectangle must hold all
  // three, its centre is the fix, and the ellipse passes through its corners.
  const auto lab = beacons(sauro_lab());
  const hal::Pose2 truth{0.0, 0.5, 0.2};
  std::array<loc::LandmarkBearing, 3> seen{seen_from(truth, lab[0]), seen_from(truth, lab[1]), seen_from(truth, lab[2])};
  seen[1].bearing_rad += 0.01;
  const auto t = loc::sauro_three_landmarks(seen, {truth.theta_rad, 0.01}, kStamp);
  ASSERT_TRUE(t.fix.valid());
  for (const auto& p : t.pair_fixes) {
    EXPECT_GE(p.x(), t.box_min.x());
    EXPECT_LE(p.x(), t.box_max.x());
    EXPECT_GE(p.y(), t.box_min.y());
    EXPECT_LE(p.y(), t.box_max.y());
  }
  // The pair (L1, L3) is untouched and exact.
  EXPECT_NEAR((t.pair_fixes[2] - Eigen::Vector2d(truth.x_m, truth.y_m)).norm(), 0.0, 1e-9);
  const Eigen::Vector2d centre = 0.5 * (t.box_min + t.box_max);
  EXPECT_NEAR(t.fix.estimate.pose.x_m, centre.x(), 1e-12);
  EXPECT_NEAR(t.fix.estimate.pose.y_m, centre.y(), 1e-12);
  const Eigen::Vector2d half = 0.5 * (t.box_max - t.box_min);
  EXPECT_GT(half.minCoeff(), 0.01);
  EXPECT_NEAR(std::pow(half.x() / t.semi_axis_x_m, 2) + std::pow(half.y() / t.semi_axis_y_m, 2), 1.0, 1e-12);
  EXPECT_NEAR(t.fix.estimate.cov(0, 0), t.semi_axis_x_m * t.semi_axis_x_m, 1e-15);
  EXPECT_NEAR(t.fix.estimate.cov(1, 1), t.semi_axis_y_m * t.semi_axis_y_m, 1e-15);
  EXPECT_EQ(t.fix.estimate.cov(0, 1), 0.0);
  EXPECT_NEAR(t.fix.estimate.cov(2, 2), 0.01 * 0.01, 1e-18);
  // With exact bearings, the floor keeps the covariance invertible.
  const std::array<loc::LandmarkBearing, 3> exact{seen_from(truth, lab[0]), seen_from(truth, lab[1]),
                                                  seen_from(truth, lab[2])};
  const auto e = loc::sauro_three_landmarks(exact, {truth.theta_rad, 0.01}, kStamp);
  EXPECT_NEAR(e.fix.estimate.cov(0, 0), 1e-6, 1e-12);
}

TEST(Sauro, DegenerateGeometryIsRefusedWithAReason) {
  const loc::CompassReading compass{0.0, 0.01};
  const hal::Pose2 origin{0.0, 0.0, 0.0};
  const Eigen::Vector2d a(1.0, 0.0), b(2.0, 0.0), c(-1.5, 0.0), off(1.0, 1.0);
  using S = loc::FixStatus;
  // Both landmarks straight ahead: one sight line.
  expect_invalid(loc::sauro_two_landmarks(seen_from(origin, a), seen_from(origin, b), compass, kStamp),
                 S::parallel_bearings, "collinear ahead");
  // The robot between them: the two lines coincide too.
  expect_invalid(loc::sauro_two_landmarks(seen_from(origin, a), seen_from(origin, c), compass, kStamp),
                 S::parallel_bearings, "robot between");
  // Within half a degree of collinear (the default refuses under one degree).
  const Eigen::Vector2d near(2.0, 2.0 * std::tan(0.5 * std::numbers::pi / 180.0));
  expect_invalid(loc::sauro_two_landmarks(seen_from(origin, a), seen_from(origin, near), compass, kStamp),
                 S::parallel_bearings, "half a degree");
  // Least squares over several landmarks all on one line through the robot.
  const std::array<loc::LandmarkBearing, 3> line{seen_from(origin, a), seen_from(origin, b), seen_from(origin, c)};
  expect_invalid(loc::sauro_least_squares(line, compass, kStamp), S::parallel_bearings, "least squares collinear");
  const auto tri = loc::sauro_three_landmarks(line, compass, kStamp);
  expect_invalid(tri.fix, S::parallel_bearings, "three collinear");
  // Too few.
  expect_invalid(loc::sauro_least_squares(std::span(line.data(), 1), compass, kStamp), S::too_few_landmarks, "one");
  expect_invalid(loc::sauro_least_squares({}, compass, kStamp), S::too_few_landmarks, "none");
  // A bearing turned round: the lines meet behind one landmark.
  auto behind = seen_from(origin, off);
  behind.bearing_rad = hal::wrap_angle(behind.bearing_rad + std::numbers::pi);
  expect_invalid(loc::sauro_two_landmarks(seen_from(origin, a), behind, compass, kStamp), S::landmark_behind,
                 "turned round");
  const std::array<loc::LandmarkBearing, 2> turned{seen_from(origin, a), behind};
  expect_invalid(loc::sauro_least_squares(turned, compass, kStamp), S::landmark_behind, "least squares turned round");
  // Not numbers.
  auto nan_bearing = seen_from(origin, off);
  nan_bearing.bearing_rad = NAN;
  expect_invalid(loc::sauro_two_landmarks(seen_from(origin, a), nan_bearing, compass, kStamp), S::bad_measurement,
                 "NaN bearing");
  expect_invalid(loc::sauro_two_landmarks(seen_from(origin, a), seen_from(origin, off), {INFINITY, 0.01}, kStamp),
                 S::bad_measurement, "infinite heading");
  auto negative = seen_from(origin, off);
  negative.std_rad = -0.1;
  const std::array<loc::LandmarkBearing, 2> neg{seen_from(origin, a), negative};
  expect_invalid(loc::sauro_least_squares(neg, compass, kStamp), S::bad_measurement, "negative std");
}

TEST(Sauro, NeverNaNOnRandomInput) {
  // Whatever comes in (wild bearings, landmarks on top of each other or of the robot,
  // zero noise), the answer is a valid fix with a finite covariance or a reason.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-3.0, 3.0), angle(-4.0, 4.0);
  std::uniform_int_distribution<int> n(0, 6);
  int valid = 0;
  for (int i = 0; i < 20000; ++i) {
    std::array<loc::LandmarkBearing, 6> seen{};
    const auto count = static_cast<std::size_t>(n(rng));
    for (std::size_t k = 0; k < count; ++k) {
      seen[k].landmark = (k > 0 && i % 7 == 0) ? seen[0].landmark : Eigen::Vector2d(std::round(u(rng)), u(rng));
      seen[k].bearing_rad = angle(rng);
      seen[k].std_rad = i % 5 == 0 ? 0.0 : 0.01;
    }
    const loc::CompassReading compass{angle(rng), i % 3 == 0 ? 0.0 : 0.05};
    const auto f = loc::sauro_least_squares(std::span(seen.data(), count), compass, kStamp);
    const auto p = loc::sauro_two_landmarks(seen[0], seen[1], compass, kStamp);
    for (const auto* fix : {&f, &p}) {
      const auto cov = loc::covariance_matrix(fix->estimate);
      ASSERT_TRUE(std::isfinite(fix->estimate.pose.x_m) && std::isfinite(fix->estimate.pose.y_m) &&
                  std::isfinite(fix->estimate.pose.theta_rad) && cov.allFinite())
          << i;
      if (fix->valid()) {
        EXPECT_TRUE(loc::is_covariance(cov)) << i;
        ++valid;
      }
    }
  }
  EXPECT_GT(valid, 1000);  // the random draws do produce fixes, not only refusals
}

TEST(Sauro, NoisyOracleBearingsMatchTheCovariance) {
  // The lab, the oracle seeing all three LEDs (no false positives, no misses) with 0.3
  // degree bearing noise, the compass with 1 degree noise.
  const auto lab_field = sauro_lab();
  const auto lab = beacons(lab_field);
  mocks::PerceptOracleConfig oc;
  oc.fov_rad = 2.0 * std::numbers::pi;
  oc.use_head = false;
  oc.max_range_m = 20.0;
  oc.bearing_noise_rad = 0.3 * std::numbers::pi / 180.0;
  oc.recognition_rate = 1.0;
  oc.false_positive_rate = 0.0;
  const double compass_std = 1.0 * std::numbers::pi / 180.0;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n01;
  std::uniform_real_distribution<double> ux(-4.0, 3.5), uy(-2.2, 2.2), ut(-std::numbers::pi, std::numbers::pi);
  const int trials = 600;
  double nees_least = 0.0, nees_pair = 0.0, nees_three_xy = 0.0, nees_overconfident = 0.0;
  double err2_least = 0.0, err2_three = 0.0, err2_heading = 0.0, err2_compass = 0.0;
  int three_inside_95 = 0;
  for (int i = 0; i < trials; ++i) {
    const hal::Pose2 truth{ux(rng), uy(rng), ut(rng)};
    auto wc = touchline::testing::quiet_world(10.0, 6.0);
    wc.robot.start = truth;
    mocks::SimWorld world(wc);
    mocks::PerceptOracle oracle(world, lab_field, oc, 100 + static_cast<std::uint64_t>(i));
    std::array<field::LandmarkObservation, 8> obs{};
    const auto n = oracle.observe(kStamp, obs);
    ASSERT_EQ(n, 3u) << i;
    std::array<loc::LandmarkBearing, 3> seen{};
    for (std::size_t k = 0; k < 3; ++k) {
      ASSERT_EQ(obs[k].kind, field::LandmarkKind::beacon);
      seen[k] = {lab[obs[k].index], obs[k].bearing_rad, obs[k].bearing_std_rad};
    }
    const loc::CompassReading compass{hal::wrap_angle(truth.theta_rad + compass_std * n01(rng)), compass_std};
    const auto f = loc::sauro_least_squares(seen, compass, obs[0].stamp);
    ASSERT_TRUE(f.valid()) << i << ": " << loc::describe(f.status);
    EXPECT_EQ(f.stamp, kStamp);
    nees_least += loc::pose_nees(f.estimate, truth);
    err2_least += std::pow(f.estimate.pose.x_m - truth.x_m, 2) + std::pow(f.estimate.pose.y_m - truth.y_m, 2);
    err2_heading += std::pow(hal::wrap_angle(f.estimate.pose.theta_rad - truth.theta_rad), 2);
    err2_compass += std::pow(hal::wrap_angle(compass.heading_rad - truth.theta_rad), 2);
    // The same fix told the noise is half what it is: the band below must reject it.
    auto halved = seen;
    for (auto& b : halved) b.std_rad *= 0.5;
    const auto over = loc::sauro_least_squares(halved, {compass.heading_rad, compass.std_rad * 0.5}, kStamp);
    ASSERT_TRUE(over.valid());
    nees_overconfident += loc::pose_nees(over.estimate, truth);
    const auto p = loc::sauro_two_landmarks(seen[0], seen[2], compass, kStamp);
    ASSERT_TRUE(p.valid()) << i;
    nees_pair += loc::pose_nees(p.estimate, truth);
    const auto t = loc::sauro_three_landmarks(seen, compass, kStamp);
    ASSERT_TRUE(t.fix.valid()) << i;
    const double d2 = loc::position_nees(t.fix.estimate, truth);
    nees_three_xy += d2;
    if (d2 <= loc::chi2_quantile(0.95, 2)) ++three_inside_95;
    err2_three += std::pow(t.fix.estimate.pose.x_m - truth.x_m, 2) + std::pow(t.fix.estimate.pose.y_m - truth.y_m, 2);
  }
  expect_consistent(nees_least, trials, 3, "SAURO least squares, 3 LEDs");
  expect_consistent(nees_pair, trials, 3, "SAURO pair L1 L3");
  EXPECT_GT(nees_overconfident, loc::chi2_quantile(0.9995, 3 * trials)) << "the band cannot tell a wrong covariance";
  std::cout << "position RMSE: least squares " << std::sqrt(err2_least / trials) << " m, paper's three-fix centre "
            << std::sqrt(err2_three / trials) << " m\n"
            << "paper's ellipse as a covariance: mean position NEES " << nees_three_xy / trials << ", truth inside its 95% "
            << "ellipse in " << 100.0 * three_inside_95 / trials << "% of fixes\n";
  // The paper's ellipse is the spread of the three fixes, which a compass error moves
  // together: measured, it holds the truth far less often than a covariance would (see
  // docs/localization.md). The least-squares fix is no worse on average.
  EXPECT_LT(three_inside_95, 0.8 * trials);
  // Three bearings also carry the heading, weakly from 2 m of LEDs seen 3-9 m away:
  // least squares is no worse than the compass alone (measured: 1.00 against 1.02 deg).
  std::cout << "heading RMSE: least squares " << std::sqrt(err2_heading / trials) * 180.0 / std::numbers::pi
            << " deg, compass " << std::sqrt(err2_compass / trials) * 180.0 / std::numbers::pi << " deg\n";
  EXPECT_LE(err2_heading, err2_compass * 1.01);
  EXPECT_LE(err2_least, err2_three * 1.05);
}

TEST(Sauro, NoisyRandomLayoutsMatchTheCovariance) {
  // 3 to 6 landmarks 1 to 6 m away in any direction, bearings with 0.5 degree noise, the
  // compass with 2 degrees: least squares stays consistent away from the lab's layout.
  std::mt19937_64 rng(21);
  std::normal_distribution<double> n01;
  std::uniform_real_distribution<double> dist(1.0, 6.0), ang(-std::numbers::pi, std::numbers::pi);
  std::uniform_int_distribution<int> count(3, 6);
  const double bearing_std = 0.5 * std::numbers::pi / 180.0, compass_std = 2.0 * std::numbers::pi / 180.0;
  const int trials = 1000;
  double nees = 0.0;
  for (int i = 0; i < trials; ++i) {
    const hal::Pose2 truth{0.5, -0.2, ang(rng)};
    std::array<loc::LandmarkBearing, 6> seen{};
    const auto n = static_cast<std::size_t>(count(rng));
    for (std::size_t k = 0; k < n; ++k) {
      const double a = ang(rng), d = dist(rng);
      seen[k] = seen_from(truth, Eigen::Vector2d(truth.x_m + d * std::cos(a), truth.y_m + d * std::sin(a)), bearing_std);
      seen[k].bearing_rad = hal::wrap_angle(seen[k].bearing_rad + bearing_std * n01(rng));
    }
    const loc::CompassReading compass{hal::wrap_angle(truth.theta_rad + compass_std * n01(rng)), compass_std};
    const auto f = loc::sauro_least_squares(std::span(seen.data(), n), compass, kStamp);
    ASSERT_TRUE(f.valid()) << i << ": " << loc::describe(f.status);
    nees += loc::pose_nees(f.estimate, truth);
  }
  expect_consistent(nees, trials, 3, "SAURO least squares, random layouts");
}

TEST(Sauro, FixesAllocateNothing) {
  const auto lab = beacons(sauro_lab());
  const hal::Pose2 truth{-1.0, 0.5, 0.3};
  const std::array<loc::LandmarkBearing, 3> seen{seen_from(truth, lab[0]), seen_from(truth, lab[1]), seen_from(truth, lab[2])};
  const loc::CompassReading compass{0.3, 0.01};
  const auto before = touchline::testing::heap_allocations();
  int valid = 0;
  for (int i = 0; i < 10; ++i) {
    valid += loc::sauro_two_landmarks(seen[0], seen[1], compass, kStamp).valid();
    valid += loc::sauro_three_landmarks(seen, compass, kStamp).fix.valid();
    valid += loc::sauro_least_squares(seen, compass, kStamp).valid();
  }
  EXPECT_EQ(touchline::testing::heap_allocations(), before);
  EXPECT_EQ(valid, 30);
}
