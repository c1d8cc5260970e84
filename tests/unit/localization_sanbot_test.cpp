// SanBot self-localization (paper 003): one coded landmark with its own pose gives the
// robot's pose. Exact geometry at the paper's home and in random layouts, the layouts where
// the paper's sign rules (eq. 8) fail, degenerate sightings, and noisy sightings from the
// percept oracle whose errors must match the covariance.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <iostream>
#include <numbers>
#include <random>
#include <string>

#include "../vision/qr_frames.hpp"
#include "heap_counter.hpp"
#include "sim_fixtures.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/localization/geometry.hpp"
#include "touchline/localization/sanbot.hpp"
#include "touchline/localization/sanbot_method.hpp"
#include "touchline/mocks/percept_oracle.hpp"

namespace hal = touchline::hal;
namespace loc = touchline::localization;
namespace field = touchline::field;
namespace mocks = touchline::mocks;

namespace {
constexpr double kMm = 0.001;
constexpr double kDeg = std::numbers::pi / 180.0;
const hal::Timestamp kStamp = hal::Timestamp::from_seconds(3.25);

field::Field sanbot_home() {
  return touchline::boards::load_field(std::string(TOUCHLINE_SOURCE_DIR) + "/boards/fields/sanbot-home.toml");
}

loc::CodedLandmarkPose pose_of(const field::CodedLandmark& c) {
  return {Eigen::Vector2d(c.center[0], c.center[1]), c.facing_rad};
}

// The exact sighting of `code` from `robot`.
loc::CodeSighting sight(const hal::Pose2& robot, const loc::CodedLandmarkPose& code) {
  const Eigen::Vector2d to = code.center - Eigen::Vector2d(robot.x_m, robot.y_m);
  loc::CodeSighting s;
  s.range_m = to.norm();
  s.bearing_rad = hal::wrap_angle(std::atan2(to.y(), to.x()) - robot.theta_rad);
  // The code's orientation: the optical axis from the direction into the code.
  s.orientation_rad = hal::wrap_angle(robot.theta_rad - (code.facing_rad + std::numbers::pi));
  s.range_std_m = 0.013;  // the paper's 1.3 cm and 2 degrees (sec. 4.2)
  s.bearing_std_rad = 1.0 * kDeg;
  s.orientation_std_rad = 2.0 * kDeg;
  return s;
}

// A robot `range` from the code, `off` radians off its normal, looking `look` radians
// away from the code's centre.
hal::Pose2 in_front(const loc::CodedLandmarkPose& code, double range, double off, double look) {
  const double dir = code.facing_rad + off;  // from the code to the robot
  const Eigen::Vector2d p = code.center + range * Eigen::Vector2d(std::cos(dir), std::sin(dir));
  return {p.x(), p.y(), hal::wrap_angle(dir + std::numbers::pi + look)};
}

void expect_pose(const loc::PoseFix& f, const hal::Pose2& truth, const std::string& what) {
  ASSERT_TRUE(f.valid()) << what << ": " << loc::describe(f.status);
  EXPECT_NEAR(f.estimate.pose.x_m, truth.x_m, kMm) << what;
  EXPECT_NEAR(f.estimate.pose.y_m, truth.y_m, kMm) << what;
  EXPECT_NEAR(hal::wrap_angle(f.estimate.pose.theta_rad - truth.theta_rad), 0.0, 0.1 * kDeg) << what;
  EXPECT_EQ(f.method, loc::FixMethod::sanbot);
  EXPECT_EQ(f.stamp, kStamp);
  EXPECT_TRUE(loc::is_covariance(loc::covariance_matrix(f.estimate))) << what;
}

// The paper's eqs. (7)-(8) with its sign rules, read as the rotation they are for a robot
// looking along the y axis: z_y ahead, d to the right (eqs. 1, 3), alpha = atan(d / z_y)
// (eq. 4), theta_R = alpha + theta_L - 180 (eq. 7); x_R = x_L + d, y_R = y_L + z_y when the
// robot looks along -y, both signs minus when it has turned round to look along +y (eq. 8
// and the text after it). This is the most favourable reading: it matches the paper's own
// Table 2 (stop 3 at L3).
hal::Pose2 paper_sign_rules(const loc::CodedLandmarkPose& code, const loc::CodeSighting& s, const hal::Pose2& robot) {
  const double z_y = s.range_m * std::cos(s.bearing_rad);
  const double d = -s.range_m * std::sin(s.bearing_rad);
  const double theta = hal::wrap_angle(std::atan(d / z_y) + code.facing_rad - std::numbers::pi);
  const double sign = std::sin(robot.theta_rad) > 0.0 ? -1.0 : 1.0;  // turned round to look along +y
  return {code.center.x() + sign * d, code.center.y() + sign * z_y, theta};
}

double position_error(const hal::Pose2& a, const hal::Pose2& b) { return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m); }
}  // namespace

TEST(Sanbot, ExactAtThePapersHome) {
  const auto home = sanbot_home();
  ASSERT_EQ(home.coded_landmarks.size(), 7u);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> range(0.3, 2.0), off(-60.0 * kDeg, 60.0 * kDeg), look(-30.0 * kDeg, 30.0 * kDeg);
  for (const auto& c : home.coded_landmarks) {
    const auto code = pose_of(c);
    for (int i = 0; i < 200; ++i) {
      const auto truth = in_front(code, range(rng), off(rng), look(rng));
      expect_pose(loc::sanbot_fix(code, sight(truth, code), kStamp), truth, c.id + " #" + std::to_string(i));
    }
  }
}

TEST(Sanbot, AtThePapersStops) {
  // Table 2's seven true stops (cm, the paper's frame; heading alpha_R^g clockwise from
  // +y), each reading its own landmark, in the field's frame (x = x/100 - 0.20,
  // y = y/100 - 3.025, theta = 90 deg - alpha). Exact sightings give the stop back; the
  // standard deviations the covariance predicts for the paper's noise (1.3 cm, 2 degrees,
  // sec. 4.2; 1 degree of bearing) are printed beside the paper's measured ones.
  const auto home = sanbot_home();
  struct Stop { double x_cm, y_cm, alpha_deg, sx_cm, sy_cm, sa_deg; };
  const std::array<Stop, 7> table2{{{97.0, 108.0, -65.0, 2.00, 3.63, 9.34},
                                    {120.0, 160.0, 30.0, 2.55, 6.97, 5.06},
                                    {110.0, 288.0, 5.0, 1.74, 4.42, 3.09},
                                    {54.0, 442.0, 3.0, 1.35, 4.08, 2.98},
                                    {18.0, 522.0, -85.0, 1.2, 6.90, 1.05},
                                    {-78.0, 434.0, 98.0, 3.10, 5.70, 1.51},
                                    {-128.0, 240.0, -85.0, 1.40, 4.92, 2.10}}};
  for (std::size_t i = 0; i < table2.size(); ++i) {
    const auto code = pose_of(home.coded_landmarks[i]);
    const hal::Pose2 truth{table2[i].x_cm / 100.0 - 0.20, table2[i].y_cm / 100.0 - 3.025,
                           hal::wrap_angle((90.0 - table2[i].alpha_deg) * kDeg)};
    const auto f = loc::sanbot_fix(code, sight(truth, code), kStamp);
    expect_pose(f, truth, "stop " + std::to_string(i + 1));
    std::cout << "stop " << i + 1 << " (" << home.coded_landmarks[i].id << "): predicted std x "
              << 100.0 * std::sqrt(f.estimate.cov(0, 0)) << " cm, y " << 100.0 * std::sqrt(f.estimate.cov(1, 1))
              << " cm, theta " << std::sqrt(f.estimate.cov(2, 2)) / kDeg << " deg; paper measured " << table2[i].sx_cm
              << ", " << table2[i].sy_cm << ", " << table2[i].sa_deg << "\n";
  }
}

TEST(Sanbot, ExactInRandomLayouts) {
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(-10.0, 10.0), facing(-std::numbers::pi, std::numbers::pi),
      range(0.2, 6.0), off(-85.0 * kDeg, 85.0 * kDeg), look(-std::numbers::pi, std::numbers::pi);
  for (int i = 0; i < 5000; ++i) {
    const loc::CodedLandmarkPose code{Eigen::Vector2d(u(rng), u(rng)), facing(rng)};
    const auto truth = in_front(code, range(rng), off(rng), look(rng));  // even with the code behind the robot
    expect_pose(loc::sanbot_fix(code, sight(truth, code), kStamp), truth, "layout " + std::to_string(i));
  }
}

TEST(Sanbot, ThePapersSignRulesFailWhereTheGeneralRotationDoesNot) {
  const auto home = sanbot_home();
  // Where the rules were written for: L3 faces -y, and a robot on its normal looks
  // straight along +y at it. Both agree with the truth.
  const auto l3 = pose_of(home.coded_landmarks[2]);
  const auto square = in_front(l3, 1.5, 0.0, 0.0);
  EXPECT_NEAR(square.theta_rad, std::numbers::pi / 2.0, 1e-12);
  const auto s3 = sight(square, l3);
  EXPECT_LT(position_error(paper_sign_rules(l3, s3, square), square), 1e-9);
  expect_pose(loc::sanbot_fix(l3, s3, kStamp), square, "L3 square");
  // L2 faces -120 degrees (the paper's alpha_L = 210): a robot on its normal 1.2 m away,
  // looking at it. The sign rules put it ~1 m off; the rotation is exact.
  const auto l2 = pose_of(home.coded_landmarks[1]);
  const auto at_l2 = in_front(l2, 1.2, 0.0, 0.0);
  const auto s2 = sight(at_l2, l2);
  const double rules_l2 = position_error(paper_sign_rules(l2, s2, at_l2), at_l2);
  EXPECT_GT(rules_l2, 0.5);
  expect_pose(loc::sanbot_fix(l2, s2, kStamp), at_l2, "L2 on its normal");
  // L1 faces +x: the rules move the robot along y instead of x.
  const auto l1 = pose_of(home.coded_landmarks[0]);
  const auto at_l1 = in_front(l1, 1.0, 0.0, 0.0);
  const auto s1 = sight(at_l1, l1);
  const double rules_l1 = position_error(paper_sign_rules(l1, s1, at_l1), at_l1);
  EXPECT_GT(rules_l1, 1.0);
  expect_pose(loc::sanbot_fix(l1, s1, kStamp), at_l1, "L1 on its normal");
  // Even at L3, off the normal (20 degrees) and looking 10 degrees beside the code, eq. (7)
  // with eq. (4) takes the bearing for the code's orientation: heading and position drift.
  const auto askew = in_front(l3, 1.5, 20.0 * kDeg, 10.0 * kDeg);
  const auto sa = sight(askew, l3);
  const auto rules_askew = paper_sign_rules(l3, sa, askew);
  EXPECT_GT(std::abs(hal::wrap_angle(rules_askew.theta_rad - askew.theta_rad)), 5.0 * kDeg);
  EXPECT_GT(position_error(rules_askew, askew), 0.1);
  expect_pose(loc::sanbot_fix(l3, sa, kStamp), askew, "L3 askew");
  std::cout << "sign rules' position error: L2 " << rules_l2 << " m, L1 " << rules_l1 << " m, L3 askew "
            << position_error(rules_askew, askew) << " m\n";
}

TEST(Sanbot, DegenerateSightingsAreRefusedWithAReason) {
  const loc::CodedLandmarkPose code{Eigen::Vector2d(1.0, 2.0), 0.5};
  const auto good = sight(in_front(code, 1.0, 0.2, 0.1), code);
  ASSERT_TRUE(loc::sanbot_fix(code, good, kStamp).valid());
  using S = loc::FixStatus;
  auto expect_refused = [&](loc::CodeSighting s, S why, const char* what) {
    const auto f = loc::sanbot_fix(code, s, kStamp);
    EXPECT_EQ(f.status, why) << what << ": " << loc::describe(f.status);
    EXPECT_TRUE(std::isfinite(f.estimate.pose.x_m) && std::isfinite(f.estimate.pose.theta_rad)) << what;
    EXPECT_EQ(f.stamp, kStamp);
  };
  auto s = good;
  s.range_m = 0.0;
  expect_refused(s, S::bad_measurement, "zero range");
  s.range_m = -1.0;
  expect_refused(s, S::bad_measurement, "negative range");
  s = good;
  s.bearing_rad = NAN;
  expect_refused(s, S::bad_measurement, "NaN bearing");
  s = good;
  s.orientation_std_rad = INFINITY;
  expect_refused(s, S::bad_measurement, "infinite std");
  // A sighting that would put the camera behind the code (the code's orientation turned
  // round), or exactly edge-on.
  s = good;
  s.orientation_rad = hal::wrap_angle(s.orientation_rad + std::numbers::pi);
  expect_refused(s, S::code_seen_from_behind, "from behind");
  s = good;
  s.orientation_rad = std::numbers::pi / 2.0 + 1e-9 - s.bearing_rad;
  expect_refused(s, S::code_seen_from_behind, "edge-on");
  auto bad_code = code;
  bad_code.facing_rad = NAN;
  EXPECT_EQ(loc::sanbot_fix(bad_code, good, kStamp).status, S::bad_measurement);
}

TEST(Sanbot, SightingFromTheImage) {
  // A pinhole camera at the origin looking along +x, f = 600 px; a 16.5 cm code at 1.2 m.
  const double f = 600.0, side = 0.165;
  // Project the code's four corners for a code centred at (x, y) turned `alpha` (its
  // printed side toward the camera), and measure what the paper measures.
  auto image_of = [&](double x, double y, double alpha) {
    const double facing = std::numbers::pi - alpha;  // optical axis +x: theta_R = 0
    const Eigen::Vector2d along(std::sin(facing), -std::cos(facing));  // across the code, to +y at alpha = 0
    const Eigen::Vector2d centre(x, y);
    const Eigen::Vector2d left = centre + 0.5 * side * along;   // image left is +y
    const Eigen::Vector2d right = centre - 0.5 * side * along;
    loc::CodeImage im;
    im.focal_px = f;
    im.left_edge_px = f * side / left.x();
    im.right_edge_px = f * side / right.x();
    im.width_px = f * (left.y() / left.x() - right.y() / right.x());
    im.offset_px = -f * y / x;  // the centre's column (first order, as the paper)
    return im;
  };
  // Square to the image plane, off the axis: eqs. (1), (3), (4) are exact.
  auto s = loc::sighting_from_image(image_of(1.2, -0.3, 0.0), side);
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->range_m, std::hypot(1.2, 0.3), 1e-12);
  EXPECT_NEAR(s->bearing_rad, std::atan2(-0.3, 1.2), 1e-12);
  EXPECT_NEAR(s->orientation_rad, 0.0, 1e-12);
  // Turned 20 degrees either way at the image's centre: eq. (2) and the taller edge.
  for (double alpha : {20.0 * kDeg, -20.0 * kDeg}) {
    s = loc::sighting_from_image(image_of(1.2, 0.0, alpha), side);
    ASSERT_TRUE(s);
    EXPECT_NEAR(s->orientation_rad, alpha, 0.5 * kDeg) << alpha;
    EXPECT_NEAR(s->range_m, 1.2, 0.002);
    EXPECT_NEAR(s->bearing_rad, 0.0, 1e-12);
  }
  loc::CodeImage bad = image_of(1.2, 0.0, 0.0);
  bad.left_edge_px = 0.0;
  EXPECT_FALSE(loc::sighting_from_image(bad, side));
  EXPECT_FALSE(loc::sighting_from_image(image_of(1.2, 0.0, 0.0), -0.1));
}

TEST(Sanbot, NoisyOracleSightingsMatchTheCovariance) {
  // The oracle's range (3% of the range) and bearing (1 degree) of the code's centre, and
  // the code's orientation with 2 degrees of noise (the oracle has no orientation; the
  // paper's 2 degrees, sec. 4.2), from random stops in front of every code.
  const auto home = sanbot_home();
  mocks::PerceptOracleConfig oc;
  oc.use_head = false;
  oc.max_range_m = 2.5;
  oc.range_noise_rel = 0.03;
  oc.bearing_noise_rad = 1.0 * kDeg;
  oc.recognition_rate = 1.0;
  oc.false_positive_rate = 0.0;
  const double orientation_std = 2.0 * kDeg;
  std::mt19937_64 rng(6);
  std::normal_distribution<double> n01;
  std::uniform_real_distribution<double> range(0.5, 2.0), off(-40.0 * kDeg, 40.0 * kDeg), look(-15.0 * kDeg, 15.0 * kDeg);
  std::uniform_int_distribution<std::size_t> which(0, home.coded_landmarks.size() - 1);
  double nees = 0.0, nees_xy = 0.0, err2_xy = 0.0, err2_theta = 0.0;
  int trials = 0, attempts = 0;
  while (trials < 800 && attempts < 20000) {
    ++attempts;
    const auto index = which(rng);
    const auto code = pose_of(home.coded_landmarks[index]);
    const auto truth = in_front(code, range(rng), off(rng), look(rng));
    if (std::abs(truth.x_m) > 2.3 || std::abs(truth.y_m) > 2.9) continue;  // outside the home
    auto wc = touchline::testing::quiet_world(home.length_m, home.width_m);
    wc.robot.start = truth;
    mocks::SimWorld world(wc);
    mocks::PerceptOracle oracle(world, home, oc, 500 + static_cast<std::uint64_t>(attempts));
    std::array<field::LandmarkObservation, 8> obs{};
    const auto n = oracle.observe(kStamp, obs);
    const field::LandmarkObservation* seen = nullptr;
    for (std::size_t k = 0; k < n; ++k)
      if (obs[k].kind == field::LandmarkKind::coded && obs[k].index == index) seen = &obs[k];
    if (seen == nullptr) continue;  // behind an inner wall from here
    loc::CodeSighting s;
    s.range_m = seen->range_m;
    s.bearing_rad = seen->bearing_rad;
    s.range_std_m = seen->range_std_m;
    s.bearing_std_rad = seen->bearing_std_rad;
    s.orientation_rad = sight(truth, code).orientation_rad + orientation_std * n01(rng);
    s.orientation_std_rad = orientation_std;
    const auto f = loc::sanbot_fix(code, s, seen->stamp);
    ASSERT_TRUE(f.valid()) << loc::describe(f.status);
    nees += loc::pose_nees(f.estimate, truth);
    nees_xy += loc::position_nees(f.estimate, truth);
    err2_xy += std::pow(f.estimate.pose.x_m - truth.x_m, 2) + std::pow(f.estimate.pose.y_m - truth.y_m, 2);
    err2_theta += std::pow(hal::wrap_angle(f.estimate.pose.theta_rad - truth.theta_rad), 2);
    ++trials;
  }
  ASSERT_EQ(trials, 800);
  for (auto [sum, dof, what] : {std::tuple{nees, 3, "SanBot pose"}, std::tuple{nees_xy, 2, "SanBot position"}}) {
    const double lo = loc::chi2_quantile(0.0005, trials * dof);
    const double hi = loc::chi2_quantile(0.9995, trials * dof);
    std::cout << what << ": mean NEES " << sum / trials << " (" << dof << " dof; 99.9% band " << lo / trials << " .. "
              << hi / trials << ", " << trials << " trials)\n";
    EXPECT_GT(sum, lo) << what;
    EXPECT_LT(sum, hi) << what;
  }
  std::cout << "SanBot RMSE: position " << std::sqrt(err2_xy / trials) << " m, heading "
            << std::sqrt(err2_theta / trials) / kDeg << " deg\n";
}

TEST(Sanbot, AnUncertainCodePoseWidensTheCovariance) {
  // The code's pose as surveyed is off by 2 cm per coordinate and 2 degrees of facing;
  // the sighting has its own noise. Declared, the covariance matches the errors; left out,
  // the fix is overconfident and the band rejects it.
  std::mt19937_64 rng(12);
  std::normal_distribution<double> n01;
  std::uniform_real_distribution<double> range(0.5, 2.5), off(-50.0 * kDeg, 50.0 * kDeg), look(-15.0 * kDeg, 15.0 * kDeg),
      facing(-std::numbers::pi, std::numbers::pi);
  const int trials = 1000;
  double declared = 0.0, ignored = 0.0;
  for (int i = 0; i < trials; ++i) {
    const loc::CodedLandmarkPose truth_code{Eigen::Vector2d(0.3, -0.7), facing(rng)};
    const auto truth = in_front(truth_code, range(rng), off(rng), look(rng));
    auto s = sight(truth, truth_code);
    s.range_m += s.range_std_m * n01(rng);
    s.bearing_rad += s.bearing_std_rad * n01(rng);
    s.orientation_rad += s.orientation_std_rad * n01(rng);
    loc::CodedLandmarkPose surveyed = truth_code;
    surveyed.center += 0.02 * Eigen::Vector2d(n01(rng), n01(rng));
    surveyed.facing_rad += 2.0 * kDeg * n01(rng);
    surveyed.center_std_m = 0.02;
    surveyed.facing_std_rad = 2.0 * kDeg;
    const auto f = loc::sanbot_fix(surveyed, s, kStamp);
    ASSERT_TRUE(f.valid());
    declared += loc::pose_nees(f.estimate, truth);
    surveyed.center_std_m = 0.0;
    surveyed.facing_std_rad = 0.0;
    ignored += loc::pose_nees(loc::sanbot_fix(surveyed, s, kStamp).estimate, truth);
  }
  const double lo = loc::chi2_quantile(0.0005, 3 * trials), hi = loc::chi2_quantile(0.9995, 3 * trials);
  std::cout << "SanBot with an uncertain code pose: mean NEES " << declared / trials << " declared, " << ignored / trials
            << " ignored (band " << lo / trials << " .. " << hi / trials << ")\n";
  EXPECT_GT(declared, lo);
  EXPECT_LT(declared, hi);
  EXPECT_GT(ignored, hi);
  loc::CodedLandmarkPose bad{Eigen::Vector2d(0.0, 0.0), 0.0, -0.01, 0.0};
  EXPECT_EQ(loc::sanbot_fix(bad, sight(in_front(bad, 1.0, 0.0, 0.0), bad), kStamp).status, loc::FixStatus::bad_measurement);
}

TEST(Sanbot, FixAllocatesNothing) {
  const loc::CodedLandmarkPose code{Eigen::Vector2d(1.0, 2.0), 0.5};
  const auto s = sight(in_front(code, 1.0, 0.2, 0.1), code);
  const auto before = touchline::testing::heap_allocations();
  int valid = 0;
  for (int i = 0; i < 10; ++i) valid += loc::sanbot_fix(code, s, kStamp).valid();
  EXPECT_EQ(touchline::testing::heap_allocations(), before);
  EXPECT_EQ(valid, 10);
}

// The method as the robot runs it (localization/sanbot_method.hpp): a front-camera reading
// of one code, its four corners projected exactly through a pinhole lens, gives the pose.
namespace {
touchline::vision::FrontCodePercepts reading(const hal::Pose2& robot, const field::CodedLandmark& code,
                                            const hal::CameraIntrinsics& k, int id, double x, double y) {
  touchline::vision::FrontCodePercepts p;
  p.capture_time = kStamp;
  p.count = 1;
  // A camera at the robot's centre, at the code's height, looking along the heading.
  p.codes[0].corners = touchline::test::projected_corners(code, mocks::camera_pose(robot, {0.0, code.center[2]}, 0.0, 0.0), k);
  p.codes[0].payload = {id, x, y, code.facing_rad, code.size_m};
  p.codes[0].capture_time = kStamp;
  p.codes[0].refined = true;  // exact corners
  return p;
}
}  // namespace

TEST(SanbotMethod, OneCodeInTheFrontCameraGivesThePoseAtItsCaptureTime) {
  const field::Field home = sanbot_home();
  loc::SanbotMethodConfig c;
  c.front = hal::CameraIntrinsics::from_fov(1280, 1024, 60.0 * kDeg);
  loc::SanbotMethod method(home, c);
  loc::MethodInputs in;
  EXPECT_EQ(method.locate(in).status, loc::FixStatus::no_measurement);  // no reading this cycle
  const auto& l3 = home.coded_landmarks.at(2);
  for (const double off : {-12.0, 0.0, 8.0}) {
    for (const double look : {-6.0, 3.0}) {
      const hal::Pose2 robot = in_front(pose_of(l3), 1.4, off * kDeg, look * kDeg);
      const auto p = reading(robot, l3, c.front, 3, l3.center[0], l3.center[1]);
      in.codes = &p;
      const loc::PoseFix f = method.locate(in);
      SCOPED_TRACE(::testing::Message() << off << " deg off the normal, looking " << look << " deg aside");
      ASSERT_TRUE(f.valid()) << loc::describe(f.status);
      EXPECT_EQ(f.stamp, kStamp);
      EXPECT_EQ(f.method, loc::FixMethod::sanbot);
      // Exact corners, and each edge placed on its own: exact, for an upright code.
      EXPECT_NEAR(f.estimate.pose.x_m, robot.x_m, 1e-9);
      EXPECT_NEAR(f.estimate.pose.y_m, robot.y_m, 1e-9);
      EXPECT_NEAR(hal::wrap_angle(f.estimate.pose.theta_rad - robot.theta_rad), 0.0, 1e-9);
      // Its covariance: the configured 1.3 cm along the sight line, at least.
      EXPECT_GT(f.estimate.cov(0, 0) + f.estimate.cov(1, 1), 0.013 * 0.013);
    }
  }
  EXPECT_EQ(method.foreign_codes(), 0u);
  // Whole-pixel corners (the decoder's, unrefined) are not measured.
  auto coarse = reading(in_front(pose_of(l3), 1.4, 0.0, 0.0), l3, c.front, 3, l3.center[0], l3.center[1]);
  coarse.codes[0].refined = false;
  in.codes = &coarse;
  EXPECT_EQ(method.locate(in).status, loc::FixStatus::feature_not_measured);

  // The paper's eq. (2) instead: exact at the image's centre, but a code 6 degrees aside
  // looks wider than tall (the perspective stretch), and the angle is read as zero.
  c.measure = loc::SanbotMethodConfig::Measure::width;
  loc::SanbotMethod paper(home, c);
  const hal::Pose2 centred = in_front(pose_of(l3), 1.4, 0.0, 0.0);
  const auto straight = reading(centred, l3, c.front, 3, l3.center[0], l3.center[1]);
  in.codes = &straight;
  auto f = paper.locate(in);
  ASSERT_TRUE(f.valid());
  EXPECT_NEAR(f.estimate.pose.x_m, centred.x_m, 1e-9);
  EXPECT_NEAR(f.estimate.pose.y_m, centred.y_m, 1e-9);
  EXPECT_NEAR(hal::wrap_angle(f.estimate.pose.theta_rad - centred.theta_rad), 0.0, 1e-9);
  const hal::Pose2 aside = in_front(pose_of(l3), 1.4, 0.0, -6.0 * kDeg);
  const auto off_centre = reading(aside, l3, c.front, 3, l3.center[0], l3.center[1]);
  in.codes = &off_centre;
  f = paper.locate(in);
  ASSERT_TRUE(f.valid());
  EXPECT_NEAR(hal::wrap_angle(f.estimate.pose.theta_rad - aside.theta_rad), 6.0 * kDeg, 0.1 * kDeg);
}

TEST(SanbotMethod, ACodeThatIsNotTheFieldsIsRefusedAndCounted) {
  const field::Field home = sanbot_home();
  loc::SanbotMethodConfig c;
  c.front = hal::CameraIntrinsics::from_fov(1280, 1024, 60.0 * kDeg);
  loc::SanbotMethod method(home, c);
  const auto& l3 = home.coded_landmarks.at(2);
  const hal::Pose2 robot = in_front(pose_of(l3), 1.4, 0.0, 0.0);
  loc::MethodInputs in;
  // L3's id with a pose 0.5 m off (a code another robot holds up), and an id the field has not.
  for (const auto& p : {reading(robot, l3, c.front, 3, l3.center[0] + 0.5, l3.center[1]),
                        reading(robot, l3, c.front, 42, l3.center[0], l3.center[1])}) {
    in.codes = &p;
    EXPECT_EQ(method.locate(in).status, loc::FixStatus::unknown_landmark);
  }
  EXPECT_EQ(method.foreign_codes(), 2u);
  // L3's id and centre, but printed at another size, or facing another way: not L3 either
  // (both were taken for L3 before the map checked more than the centre).
  auto bigger = reading(robot, l3, c.front, 3, l3.center[0], l3.center[1]);
  bigger.codes[0].payload.size_m = 1.2 * l3.size_m;
  auto turned = reading(robot, l3, c.front, 3, l3.center[0], l3.center[1]);
  turned.codes[0].payload.facing_rad = hal::wrap_angle(l3.facing_rad + 15.0 * kDeg);
  for (const auto* p : {&bigger, &turned}) {
    in.codes = p;
    EXPECT_EQ(method.locate(in).status, loc::FixStatus::unknown_landmark);
  }
  EXPECT_EQ(method.foreign_codes(), 4u);
  // Within the tolerances (the payload's whole degrees, a print's scale), it is L3.
  auto close = reading(robot, l3, c.front, 3, l3.center[0] + 0.05, l3.center[1]);
  close.codes[0].payload.size_m = 1.05 * l3.size_m;
  close.codes[0].payload.facing_rad = hal::wrap_angle(l3.facing_rad + 5.0 * kDeg);
  in.codes = &close;
  EXPECT_NE(method.locate(in).status, loc::FixStatus::unknown_landmark);
  EXPECT_EQ(method.foreign_codes(), 4u);
  touchline::vision::FrontCodePercepts none;
  none.capture_time = kStamp;
  in.codes = &none;
  EXPECT_EQ(method.locate(in).status, loc::FixStatus::too_few_landmarks);  // read, but no code in the column
}
