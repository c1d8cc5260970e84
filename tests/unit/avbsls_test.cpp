// AVBSLS (paper 000): the distance modes, the calibration tables and their file, the pose by
// eq 17 with its covariance, and the paper's grid-block accuracy.

#include "touchline/localization/avbsls.hpp"
#include "touchline/localization/avbsls_method.hpp"
#include "touchline/localization/robot_localizer.hpp"
#include "touchline/localization/fusing_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include "heap_counter.hpp"
#include "touchline/boards/avbsls_calibration.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/vision/frame_pipeline.hpp"

namespace tl = touchline::localization;
namespace hal = touchline::hal;
namespace field = touchline::field;
namespace vision = touchline::vision;

namespace {

constexpr double kWidth = 320.0, kHeight = 240.0;
constexpr double kCx = kWidth / 2.0;
const double kHalfFov = hal::deg_to_rad(30.0);
const double kFocal = kCx / std::tan(kHalfFov);  // pixels, square
constexpr double kForward = 0.05;                // the sim-avbsls head, m ahead of the centre

// The sim-avbsls camera as a pinhole: IBDMS with D_OP = 0 and cot(theta/2) from the hfov
// (horizontal: 320 px, the pole's 20 cm; vertical: 240 px, its 60 cm).
tl::AvbslsCamera pinhole_camera() {
  tl::AvbslsCamera c;
  c.horizontal.cot_half_angle = 1.0 / std::tan(kHalfFov);
  c.horizontal.angle_rad = 2.0 * kHalfFov;
  c.horizontal.frame_px = kWidth;
  c.horizontal.object_cm = 20.0;
  c.vertical.cot_half_angle = kFocal / (kHeight / 2.0);
  c.vertical.angle_rad = 2.0 * std::atan(kHeight / 2.0 / kFocal);
  c.vertical.frame_px = kHeight;
  c.vertical.object_cm = 60.0;
  c.forward_m = kForward;
  return c;
}

std::string temp_file(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("avbsls_test_" + name + ".toml");
  std::ofstream(path) << text;
  return path.string();
}

// The exact pan table of a pinhole: the angle right of the axis, atan((X_C - c_x) / f),
// sampled every 2 px and interpolated linearly. The calibration tables are identity.
std::string pinhole_tables_text(const std::string& f_v_scale = "") {
  std::string xs, vs;
  for (int x = 0; x <= 320; x += 2) {
    xs += std::to_string(x) + ",";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.12f,", hal::rad_to_deg(std::atan((x - kCx) / kFocal)));
    vs += buf;
  }
  return "[modes]\nnear_max_cm = 190.0\nmid_max_cm = 400.0\n[pan_offset]\ninterpolation = \"linear\"\nx_c = [" + xs +
         "]\noffset_deg = [" + vs + "]\n" + f_v_scale;
}

// Perfect measurements of a pole at `pole` from the robot at `robot` with the head panned
// by `pan`: the pinhole's F_H, F_V (the pole's size over its distance from the camera), X_C.
// With `off_axis_growth` F_V grows as 1 / cos of the angle off the optical axis, as a
// pinhole's image of an upright segment does (its depth along the axis is d cos a).
tl::AvbslsInput measure(const hal::Pose2& robot, const field::Point2& pole, double pan, bool off_axis_growth = false) {
  const double cx = robot.x_m + kForward * std::cos(robot.theta_rad);
  const double cy = robot.y_m + kForward * std::sin(robot.theta_rad);
  const double d_cm = 100.0 * std::hypot(pole[0] - cx, pole[1] - cy);
  const double bearing = hal::wrap_angle(std::atan2(pole[1] - cy, pole[0] - cx) - robot.theta_rad);
  const double off_axis = bearing - pan;  // left positive
  tl::AvbslsInput in;
  in.x_c_px = kCx - kFocal * std::tan(off_axis);
  in.f_h_px = kFocal * 20.0 / d_cm;
  in.f_v_px = kFocal * 60.0 / d_cm / (off_axis_growth ? std::cos(off_axis) : 1.0);
  in.pan_rad = pan;
  in.landmark = pole;
  in.heading_rad = robot.theta_rad;
  return in;
}

tl::AvbslsNoise default_noise() { return {0.5, 0.5, hal::deg_to_rad(0.3)}; }

std::string paper_tables() { return std::string(TOUCHLINE_SOURCE_DIR) + "/localization/data/avbsls-paper.toml"; }

// Poses that see `pole` between 40 and 400 cm, head panned up to 25 degrees, the pole up to
// 25 degrees off the optical axis.
struct Case {
  hal::Pose2 robot;
  double pan;
};
std::vector<Case> cases(const field::Point2& pole, int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> dist(0.4, 4.0), around(-std::numbers::pi, std::numbers::pi),
      pan(hal::deg_to_rad(-25.0), hal::deg_to_rad(25.0)), off(hal::deg_to_rad(-25.0), hal::deg_to_rad(25.0));
  std::vector<Case> out;
  while (static_cast<int>(out.size()) < n) {
    const double d = dist(rng), at = around(rng);
    const double cx = pole[0] + d * std::cos(at), cy = pole[1] + d * std::sin(at);
    const double p = pan(rng), o = off(rng);
    // The pole is at bearing p + o from the heading: heading = direction to the pole - bearing.
    const double heading = hal::wrap_angle(at + std::numbers::pi - (p + o));
    out.push_back({{cx - kForward * std::cos(heading), cy - kForward * std::sin(heading), heading}, p});
  }
  return out;
}

}  // namespace

TEST(Avbsls, RecoversThePoseWithin1mmFromPerfectPinholeMeasurements) {
  const tl::Avbsls avbsls(tl::load_avbsls_tables(temp_file("pinhole", pinhole_tables_text())), pinhole_camera(),
                          default_noise());
  const field::Point2 pole{0.0, 2.4};
  double worst_m = 0.0, worst_deg = 0.0;
  int near = 0, mid = 0;
  for (const auto& c : cases(pole, 500, 1)) {
    const auto in = measure(c.robot, pole, c.pan);
    const auto fix = avbsls.locate(in);
    ASSERT_TRUE(fix.valid) << fix.reason;
    (fix.mode == tl::AvbslsMode::near ? near : mid)++;
    worst_m = std::max(worst_m, std::hypot(fix.estimate.pose.x_m - c.robot.x_m, fix.estimate.pose.y_m - c.robot.y_m));
    worst_deg = std::max(worst_deg, std::abs(hal::rad_to_deg(hal::wrap_angle(fix.estimate.pose.theta_rad - c.robot.theta_rad))));
  }
  EXPECT_GT(near, 20);
  EXPECT_GT(mid, 20);
  std::printf("exact pinhole: %d near, %d mid, worst %.4f mm, %.4f deg\n", near, mid, worst_m * 1000.0, worst_deg);
  EXPECT_LT(worst_m, 0.001);
  EXPECT_LT(worst_deg, 0.1);
}

// With F_V growing off-axis (a pinhole's upright segment), identity tables are wrong by up to
// 1 / cos 25 = 10 % in the mid mode; the eq 19 scale table cos(atan((X_C - c_x) / f)), read
// from the file, puts it right again.
TEST(Avbsls, TheFileScaleTableOfEq19UndoesTheOffAxisGrowthOfFV) {
  std::string xs, vs;
  for (int x = 0; x <= 320; x += 2) {
    xs += std::to_string(x) + ",";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.12f,", std::cos(std::atan((x - kCx) / kFocal)));
    vs += buf;
  }
  const std::string scale = "[f_v.scale]\ninterpolation = \"linear\"\nx_c = [" + xs + "]\nvalue = [" + vs + "]\n";
  const tl::Avbsls plain(tl::load_avbsls_tables(temp_file("plain", pinhole_tables_text())), pinhole_camera(),
                         default_noise());
  const tl::Avbsls scaled(tl::load_avbsls_tables(temp_file("scaled", pinhole_tables_text(scale))), pinhole_camera(),
                          default_noise());
  const field::Point2 pole{0.0, -2.4};
  double worst_plain = 0.0, worst_scaled = 0.0;
  int mid = 0;
  for (const auto& c : cases(pole, 400, 2)) {
    const auto in = measure(c.robot, pole, c.pan, true);
    const auto a = plain.locate(in), b = scaled.locate(in);
    if (b.mode != tl::AvbslsMode::mid) continue;
    ASSERT_TRUE(b.valid) << b.reason;
    ++mid;
    if (a.valid)
      worst_plain = std::max(worst_plain, std::hypot(a.estimate.pose.x_m - c.robot.x_m, a.estimate.pose.y_m - c.robot.y_m));
    worst_scaled = std::max(worst_scaled, std::hypot(b.estimate.pose.x_m - c.robot.x_m, b.estimate.pose.y_m - c.robot.y_m));
  }
  EXPECT_GT(mid, 100);
  std::printf("off-axis F_V, mid mode: without eq 19's scale worst %.1f mm, with it %.4f mm\n", worst_plain * 1000.0,
              worst_scaled * 1000.0);
  EXPECT_GT(worst_plain, 0.05);
  EXPECT_LT(worst_scaled, 0.001);
}

TEST(Avbsls, ChoosesTheModeFromTheFirstEstimateAtTheBoundaries) {
  const tl::Avbsls avbsls(tl::load_avbsls_tables(temp_file("modes", pinhole_tables_text())), pinhole_camera(),
                          default_noise());
  const field::Point2 pole{0.0, 2.4};
  const auto at = [&](double d_cm) {
    // The camera d_cm straight in front of the pole, head straight.
    const hal::Pose2 robot{0.0, 2.4 - d_cm / 100.0 - kForward, std::numbers::pi / 2.0};
    return measure(robot, pole, 0.0);
  };
  auto fix = avbsls.locate(at(189.5));
  EXPECT_TRUE(fix.valid);
  EXPECT_EQ(fix.mode, tl::AvbslsMode::near);
  EXPECT_NEAR(fix.first_estimate_cm, 189.5, 1e-9);
  EXPECT_NEAR(fix.distance_cm, 189.5, 1e-9);
  fix = avbsls.locate(at(190.5));
  EXPECT_TRUE(fix.valid);
  EXPECT_EQ(fix.mode, tl::AvbslsMode::mid);
  EXPECT_NEAR(fix.distance_cm, 190.5, 1e-9);
  fix = avbsls.locate(at(399.5));
  EXPECT_TRUE(fix.valid);
  EXPECT_EQ(fix.mode, tl::AvbslsMode::mid);
  fix = avbsls.locate(at(400.5));
  EXPECT_FALSE(fix.valid);
  EXPECT_EQ(fix.mode, tl::AvbslsMode::far);
  EXPECT_EQ(fix.status, tl::FixStatus::outside_range_model);

  // Near, the frame may cut F_V: still a fix. In the mid range F_V is needed.
  auto in = at(100.0);
  in.f_v_measured = false;
  EXPECT_TRUE(avbsls.locate(in).valid);
  in = at(300.0);
  in.f_v_measured = false;
  fix = avbsls.locate(in);
  EXPECT_FALSE(fix.valid);
  EXPECT_EQ(fix.mode, tl::AvbslsMode::mid);
  EXPECT_EQ(fix.status, tl::FixStatus::feature_not_measured);
  const auto refused = fix.pose_fix(hal::Timestamp::from_ns(5));
  EXPECT_FALSE(refused.valid());
  EXPECT_EQ(refused.method, tl::FixMethod::avbsls);
  EXPECT_EQ(refused.status, tl::FixStatus::feature_not_measured);

  in = at(100.0);
  in.f_h_px = 0.0;
  EXPECT_FALSE(avbsls.locate(in).valid);
  EXPECT_EQ(avbsls.locate(in).status, tl::FixStatus::bad_measurement);
  in = at(100.0);
  in.pan_rad = std::nan("");
  EXPECT_FALSE(avbsls.locate(in).valid);
  in = at(100.0);
  in.f_h_px = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(avbsls.locate(in).valid);
  in = at(100.0);
  in.heading_std_rad = -0.1;
  EXPECT_FALSE(avbsls.locate(in).valid);
  in = at(100.0);
  in.landmark[1] = std::nan("");
  EXPECT_FALSE(avbsls.locate(in).valid);
  in = at(300.0);
  in.f_v_px = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(avbsls.locate(in).valid);

  // Tables built in code are checked too.
  auto bad = avbsls.tables();
  bad.pan_offset_deg.value.pop_back();
  EXPECT_THROW(tl::Avbsls(bad, pinhole_camera(), default_noise()), std::invalid_argument);
  bad = avbsls.tables();
  bad.f_v.scale = {tl::LookupTable1D::Kind::step, {0.0}, {}};
  EXPECT_THROW(tl::Avbsls(bad, pinhole_camera(), default_noise()), std::invalid_argument);
  EXPECT_THROW(tl::Avbsls(avbsls.tables(), tl::AvbslsCamera{}, default_noise()), std::invalid_argument);
  EXPECT_THROW(tl::Avbsls(avbsls.tables(), pinhole_camera(), {0.0, 0.5, 0.01}), std::invalid_argument);
}

TEST(Avbsls, AFixIsAPoseFixTheFusingFilterTakes) {
  const tl::Avbsls avbsls(tl::load_avbsls_tables(temp_file("as-fix", pinhole_tables_text())), pinhole_camera(),
                          default_noise());
  const field::Point2 pole{0.0, 2.4};
  const hal::Pose2 robot{0.3, 1.0, 1.4};
  auto in = measure(robot, pole, 0.1);
  in.heading_std_rad = 0.02;  // a compass's; with 0 the fix's covariance is singular (below)
  const auto fix = avbsls.locate(in);
  ASSERT_TRUE(fix.valid);
  EXPECT_EQ(fix.status, tl::FixStatus::ok);
  const auto stamp = hal::Timestamp::from_ns(1'000'000);
  const auto p = fix.pose_fix(stamp);
  ASSERT_TRUE(p.valid());
  EXPECT_EQ(p.method, tl::FixMethod::avbsls);
  EXPECT_EQ(tl::name(p.method), "avbsls");
  EXPECT_EQ(p.landmarks, 1u);
  EXPECT_EQ(p.stamp, stamp);
  EXPECT_EQ(p.estimate.pose, fix.estimate.pose);
  EXPECT_EQ(p.estimate.covariance, fix.estimate.covariance);
  // The filter, started a little off, takes it and moves to the fix.
  tl::FusingFilter filter;
  tl::PoseEstimate start;
  start.pose = {robot.x_m + 0.1, robot.y_m - 0.1, robot.theta_rad};
  start.covariance = {0.04, 0, 0, 0, 0.04, 0, 0, 0, 0.01};
  ASSERT_EQ(filter.reset(start, hal::Timestamp::from_ns(0)), tl::FilterOutcome::accepted);
  EXPECT_EQ(filter.update(p), tl::FilterOutcome::accepted);
  EXPECT_LT(std::hypot(filter.state()(0) - robot.x_m, filter.state()(1) - robot.y_m), 0.02);
  // A heading taken as exact makes the fix's covariance singular: the filter refuses it
  // rather than divide by zero.
  in.heading_std_rad = 0.0;
  EXPECT_EQ(filter.update(avbsls.locate(in).pose_fix(stamp)), tl::FilterOutcome::bad_covariance);
}

TEST(Avbsls, ThePapersTablesAreEq20AndTheLegibleRulesOfEq18And19) {
  const auto t = tl::load_avbsls_tables(paper_tables());
  EXPECT_DOUBLE_EQ(t.near_max_cm, 190.0);
  EXPECT_DOUBLE_EQ(t.mid_max_cm, 400.0);
  EXPECT_DOUBLE_EQ(t.pan_offset_deg.at(5.0), -25.0);
  EXPECT_DOUBLE_EQ(t.pan_offset_deg.at(42.9), -25.0);
  EXPECT_DOUBLE_EQ(t.pan_offset_deg.at(43.0), -20.0);
  EXPECT_DOUBLE_EQ(t.pan_offset_deg.at(137.0), -5.0);
  EXPECT_DOUBLE_EQ(t.pan_offset_deg.at(150.0), 0.0);
  EXPECT_DOUBLE_EQ(t.pan_offset_deg.at(183.0), 10.0);
  EXPECT_DOUBLE_EQ(t.pan_offset_deg.at(255.9), 20.0);
  EXPECT_DOUBLE_EQ(t.pan_offset_deg.at(256.0), 25.0);
  EXPECT_DOUBLE_EQ(t.pan_offset_deg.at(400.0), 25.0) << "the outer bands extend outwards";
  EXPECT_DOUBLE_EQ(t.pan_offset_deg.slope(100.0), 0.0);
  // Table 1's X_C at 25 degrees either side fall in eq 20's outer bands.
  for (double x : {35.0, 33.0, 30.0}) EXPECT_DOUBLE_EQ(t.pan_offset_deg.at(x), -25.0);
  for (double x : {264.0, 261.0, 262.0, 263.0}) EXPECT_DOUBLE_EQ(t.pan_offset_deg.at(x), 25.0);
  // Eq 18.
  EXPECT_DOUBLE_EQ(t.f_h.apply(80.0, 30.0), 70.0);
  EXPECT_DOUBLE_EQ(t.f_h.apply(72.0, 300.0), 62.0);
  EXPECT_DOUBLE_EQ(t.f_h.apply(60.0, 30.0), 52.0);
  EXPECT_DOUBLE_EQ(t.f_h.apply(75.0, 50.0), 65.0);
  EXPECT_DOUBLE_EQ(t.f_h.apply(60.0, 240.0), 54.0);
  EXPECT_DOUBLE_EQ(t.f_h.apply(40.0, 50.0), 36.0);
  EXPECT_DOUBLE_EQ(t.f_h.apply(80.0, 150.0), 80.0) << "no correction at the centre";
  // Eq 19.
  EXPECT_DOUBLE_EQ(t.f_v.apply(60.0, 20.0), 59.0);
  EXPECT_DOUBLE_EQ(t.f_v.apply(50.0, 20.0), 50.0);
  EXPECT_DOUBLE_EQ(t.f_v.apply(60.0, 150.0), 60.0);

  // The paper's step table with the pinhole camera: a pole at X_C 100 (pinhole: 12.2 degrees
  // right) is read as 10 degrees, the step table's quantisation.
  const tl::Avbsls avbsls(t, pinhole_camera(), default_noise());
  tl::AvbslsInput in;
  in.f_h_px = 60.0;
  in.f_v_px = 180.0;
  in.x_c_px = 100.0;
  in.pan_rad = hal::deg_to_rad(5.0);
  const auto fix = avbsls.locate(in);
  ASSERT_TRUE(fix.valid);
  EXPECT_NEAR(hal::rad_to_deg(fix.bearing_rad), 5.0 - (-10.0), 1e-9);

  // The file's std_deg (the 5 degree bands' quantisation) widens the fix across the line of
  // sight by r * sigma: here the pole is straight ahead along +x, so across is y.
  EXPECT_DOUBLE_EQ(t.pan_offset_std_deg, 1.44);
  auto no_std = t;
  no_std.pan_offset_std_deg = 0.0;
  const tl::Avbsls tight(no_std, pinhole_camera(), default_noise());
  in.pan_rad = 0.0;
  in.x_c_px = 150.0;  // band [138, 160): offset 0
  const auto wide_fix = avbsls.locate(in), tight_fix = tight.locate(in);
  ASSERT_TRUE(wide_fix.valid && tight_fix.valid);
  const double r = wide_fix.distance_cm / 100.0;
  EXPECT_NEAR(wide_fix.estimate.cov(1, 1) - tight_fix.estimate.cov(1, 1), std::pow(r * hal::deg_to_rad(1.44), 2), 1e-12);
  EXPECT_DOUBLE_EQ(wide_fix.estimate.cov(0, 0), tight_fix.estimate.cov(0, 0));
}

TEST(Avbsls, ABadTableFileNamesTheFileTheLineWhatWasExpectedAndWhatWasFound) {
  const auto expect_error = [](const std::string& name, const std::string& text, const std::string& line,
                               const std::string& what) {
    const auto path = temp_file(name, text);
    try {
      (void)tl::load_avbsls_tables(path);
      ADD_FAILURE() << name << ": no error";
    } catch (const std::runtime_error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path + ":" + line + ":"), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
    }
  };
  const std::string pan = "[pan_offset]\ninterpolation = \"step\"\nx_c = [0, 160, 320]\noffset_deg = [-5, 5]\n";
  expect_error("not_toml", "[pan_offset\n", "1", "not valid TOML");
  expect_error("no_pan", "[modes]\nnear_max_cm = 190.0\n", "1", "[pan_offset]: expected the table of eq 20, found nothing");
  expect_error("kind", "[pan_offset]\ninterpolation = \"cubic\"\nx_c = [0]\noffset_deg = [0]\n", "2",
               "expected \"step\" or \"linear\", found the string \"cubic\"");
  expect_error("order", "[pan_offset]\ninterpolation = \"step\"\nx_c = [0, 160, 150]\noffset_deg = [-5, 5]\n", "3",
               "expected increasing values, found 150.000000 after 160.000000");
  expect_error("count", "[pan_offset]\ninterpolation = \"step\"\nx_c = [0, 160, 320]\noffset_deg = [-5, 5, 9]\n", "4",
               "expected 2 values (one per band), found 3");
  expect_error("number", "[pan_offset]\ninterpolation = \"linear\"\nx_c = [0, \"a\"]\noffset_deg = [1, 2]\n", "3",
               "pan_offset.x_c[1]: expected a finite number, found the string \"a\"");
  expect_error("modes", "[modes]\nnear_max_cm = 500.0\nmid_max_cm = 400.0\n" + pan, "1",
               "expected 0 < near_max_cm < mid_max_cm");
  expect_error("rule_f", pan + "[[f_h.rule]]\nx_c = [[0, 43]]\nf = [72, 10]\nsubtract = 10\n", "7",
               "f_h.rule[0].f: expected a range [lo, hi] with lo < hi, found an array of 2");
  expect_error("rule_band", pan + "[[f_v.rule]]\nx_c = [[0, 43, 5]]\nf = [0, 10]\nsubtract = 1\n", "6",
               "f_v.rule[0].x_c: expected a range [lo, hi] with lo < hi, found an array of 3");
  expect_error("rule_subtract", pan + "[[f_h.rule]]\nx_c = [[0, 43]]\nf = [0, 10]\nsubtract = \"ten\"\n", "8",
               "f_h.rule[0].subtract: expected a finite number, found the string \"ten\"");
  expect_error("std", "[pan_offset]\ninterpolation = \"step\"\nx_c = [0, 160, 320]\noffset_deg = [-5, 5]\nstd_deg = -1\n",
               "5", "pan_offset.std_deg: expected a standard deviation >= 0, found -1");
  expect_error("scale", pan + "[f_h.scale]\ninterpolation = \"linear\"\nx_c = [0, 320]\nvalue = [1, -1]\n", "8",
               "f_h.scale.value: expected positive factors, found -1");
  try {
    (void)tl::load_avbsls_tables("/nonexistent/avbsls.toml");
    ADD_FAILURE() << "a missing file loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/avbsls.toml"), std::string::npos) << e.what();
  }
}

// Noisy F, X_C, pan and heading, each with the sigma the method is told: the errors'
// normalised squares (NEES, 3 degrees of freedom) average 3 within the chi-square band.
TEST(Avbsls, TheCovarianceMatchesTheErrorsOfNoisyMeasurements) {
  const auto noise = default_noise();
  const tl::Avbsls avbsls(tl::load_avbsls_tables(temp_file("nees", pinhole_tables_text())), pinhole_camera(), noise);
  const double heading_std = hal::deg_to_rad(1.0);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01(0.0, 1.0);
  const field::Point2 pole{0.0, 2.4};
  const auto all = cases(pole, 4000, 3);
  double sum = 0.0;
  int inside = 0, used = 0;
  const std::uint64_t before = touchline::testing::heap_allocations();
  for (const auto& c : all) {
    auto in = measure(c.robot, pole, c.pan);
    in.f_h_px += noise.length_px * n01(rng);
    in.f_v_px += noise.length_px * n01(rng);
    in.x_c_px += noise.x_c_px * n01(rng);
    in.pan_rad += noise.pan_rad * n01(rng);
    in.heading_rad += heading_std * n01(rng);
    in.heading_std_rad = heading_std;
    const auto fix = avbsls.locate(in);
    if (!fix.valid) continue;  // a noisy F_V just past 400 cm
    const auto& p = fix.estimate;
    const double e[3] = {p.pose.x_m - c.robot.x_m, p.pose.y_m - c.robot.y_m,
                         hal::wrap_angle(p.pose.theta_rad - c.robot.theta_rad)};
    // e^T P^-1 e by the 3x3 inverse (adjugate over determinant).
    const double a = p.cov(0, 0), b = p.cov(0, 1), cc = p.cov(0, 2), d = p.cov(1, 1), f = p.cov(1, 2), g = p.cov(2, 2);
    const double det = a * (d * g - f * f) - b * (b * g - f * cc) + cc * (b * f - d * cc);
    ASSERT_GT(det, 0.0);
    const double inv[3][3] = {{(d * g - f * f) / det, (cc * f - b * g) / det, (b * f - cc * d) / det},
                              {(cc * f - b * g) / det, (a * g - cc * cc) / det, (b * cc - a * f) / det},
                              {(b * f - cc * d) / det, (b * cc - a * f) / det, (a * d - b * b) / det}};
    double nees = 0.0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) nees += e[i] * inv[i][j] * e[j];
    sum += nees;
    if (nees < 7.815) ++inside;  // chi-square(3) 95 %
    ++used;
  }
  EXPECT_EQ(touchline::testing::heap_allocations(), before) << "locate allocates";
  ASSERT_GT(used, 3900);
  const double mean = sum / used;
  // N * mean is chi-square with 3N degrees of freedom: mean 3 +- 3.29 sqrt(6 / N) (99.9 %).
  const double band = 3.29 * std::sqrt(6.0 / used);
  std::printf("NEES over %d noisy fixes: mean %.3f (band 3 +- %.3f), %.1f %% inside the 95 %% bound\n", used, mean, band,
              100.0 * inside / used);
  EXPECT_NEAR(mean, 3.0, band);
  EXPECT_NEAR(static_cast<double>(inside) / used, 0.95, 0.015);
}

TEST(Avbsls, GridBlockAccuracyIsTheShareOfFixesInTheTrueBlock) {
  const auto board = touchline::boards::load_board(std::string(TOUCHLINE_SOURCE_DIR) + "/boards/sim-avbsls.toml");
  const auto& f = board.field.model;
  ASSERT_TRUE(f.grid);
  // Block edges: x = -4.35 + 0.3 k, y = -2.55 + 0.3 k; so 0.15 is an edge on both axes.
  const std::vector<hal::Pose2> truth = {{0.0, 0.0, 0.0}, {0.14, 0.0, 0.0}, {1.0, 1.0, 0.0}, {-4.3, -2.5, 0.0}, {4.0, 2.6, 0.0}};
  const std::vector<hal::Pose2> est = {{0.1, 0.1, 3.0}, {0.16, 0.0, 0.0}, {1.04, 1.04, 0.0}, {-4.4, -2.5, 0.0}, {4.0, 2.6, 0.0}};
  // Same block; across x = 0.15; same block (0.75..1.05, 0.95..1.25); the estimate off the
  // grid's end; both above the grid's top (y 2.55): off the grid counts as wrong.
  EXPECT_DOUBLE_EQ(tl::grid_block_accuracy(f, est, truth), 2.0 / 5.0);
  EXPECT_DOUBLE_EQ(tl::grid_block_accuracy(f, std::span(est).first(1), std::span(truth).first(1)), 1.0);
  EXPECT_DOUBLE_EQ(tl::grid_block_accuracy(f, std::span(est).subspan(1, 1), std::span(truth).subspan(1, 1)), 0.0);
  EXPECT_DOUBLE_EQ(tl::grid_block_accuracy(f, std::span<const hal::Pose2>{}, std::span<const hal::Pose2>{}), 0.0);
  EXPECT_THROW((void)tl::grid_block_accuracy(f, est, std::span(truth).first(2)), std::invalid_argument);
  field::Field no_grid = f;
  no_grid.grid.reset();
  EXPECT_THROW((void)tl::grid_block_accuracy(no_grid, est, truth), std::invalid_argument);
}

// --- on rendered frames ----------------------------------------------------------------
//
// The sim-avbsls board's camera and pipeline (its colour table, the pole detector on its YUYV
// frames) on the kid-size field as its renderer draws it, calibrated as on a robot
// (boards/avbsls_calibration.hpp). Then fixes from poses all over the field against the true
// pose.

namespace {

namespace boards = touchline::boards;

class RenderedPoles {
 public:
  RenderedPoles()
      : board_(boards::load_board(std::string(TOUCHLINE_SOURCE_DIR) + "/boards/sim-avbsls.toml")), viewer_(board_, 11) {}

  const boards::Board& board() const { return board_; }
  const field::Field& field() const { return board_.field.model; }
  const vision::FramePipelineConfig& config() const { return viewer_.config(); }
  std::optional<vision::PoleObservation> see(const hal::Pose2& robot, double pan, std::size_t index) {
    return viewer_.see(robot, pan, index);
  }

  // The robot facing pole `index` from `d_m` away (camera to the pole's axis), head panned.
  hal::Pose2 facing(std::size_t index, double d_m, double from_rad) const {
    const auto& at = field().poles[index].position;
    const double cx = at[0] + d_m * std::cos(from_rad), cy = at[1] + d_m * std::sin(from_rad);
    const double heading = from_rad + std::numbers::pi;
    const double forward = config().camera_forward_m;
    return {cx - forward * std::cos(heading), cy - forward * std::sin(heading), hal::wrap_angle(heading)};
  }

 private:
  boards::Board board_;
  boards::SimPoleViewer viewer_;
};

}  // namespace

TEST(Avbsls, OnRenderedFramesOfTheKidSizeFieldMostFixesFallInTheTrueGridBlock) {
  RenderedPoles world;
  // Calibrated as on a robot (boards/avbsls_calibration.hpp, `touchline calibrate avbsls`):
  // IBDMS from pole 0 straight ahead at known distances, the eq 18/19 scale tables and the eq
  // 20 table from the pole panned across the frame.
  const auto cal = boards::calibrate_avbsls(world.board());
  const auto& h = cal.horizontal;
  const auto& v = cal.vertical;
  const std::string file = temp_file("rendered", boards::avbsls_calibration_toml(cal, "the test"));
  const tl::AvbslsCamera camera =
      tl::load_avbsls_camera(file, tl::IbdmsLines::least_squares, world.config().camera_forward_m);
  const tl::Avbsls calibrated(tl::load_avbsls_tables(file), camera, default_noise());
  // The improved IBDMS (sec. 3.6): a BPN per mode trained on the same calibration samples.
  tl::Avbsls refined(calibrated.tables(), camera, default_noise());
  {
    std::vector<tl::BpnSample> near_s, mid_s;
    for (const auto& s : h) near_s.push_back({s.length_px, camera.horizontal.distance_cm(s.length_px, camera.horizontal.d_op_cm), s.distance_cm});
    for (const auto& s : v) mid_s.push_back({s.length_px, camera.vertical.distance_cm(s.length_px, camera.vertical.d_op_cm), s.distance_cm});
    tl::AvbslsBpns bpns;
    bpns.near = tl::AvbslsBpn::train(near_s, 20000);
    bpns.mid = tl::AvbslsBpn::train(mid_s, 20000);
    refined.set_refinement(bpns);
  }
  std::vector<hal::Pose2> bpn_truth, bpn_fixes;
  double sum_sq_bpn = 0.0;
  tl::AvbslsTables plain_tables = calibrated.tables();  // without eqs 18, 19
  plain_tables.f_h = {};
  plain_tables.f_v = {};
  const tl::Avbsls uncalibrated(plain_tables, camera, default_noise());

  // Poses on the field (inside its 7.4 x 5.4 m area) that see either pole 70 to 400 cm away.
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> dist(0.7, 4.0), side(-std::numbers::pi, 0.0),
      angle(hal::deg_to_rad(-25.0), hal::deg_to_rad(25.0));
  std::vector<hal::Pose2> truth, fixes, plain_fixes;
  double sum_sq = 0.0, worst = 0.0, sum_sq_plain = 0.0;
  double sum_nees = 0.0, mode_sq[2] = {0.0, 0.0};
  int mode_n[2] = {0, 0};
  int tried = 0, no_fix = 0, inside = 0;
  while (tried < 240) {
    const std::size_t index = static_cast<std::size_t>(tried % 2);
    const auto& pole = world.field().poles[index].position;
    const double toward_field = index == 0 ? 0.0 : std::numbers::pi;  // pole 0 is at +y: look from -y
    auto robot = world.facing(index, dist(rng), side(rng) + toward_field);
    if (std::abs(robot.x_m) > 3.7 || std::abs(robot.y_m) > 2.7) continue;
    ++tried;
    const double p = angle(rng), off = angle(rng);  // head pan; the pole off the optical axis (left +)
    robot.theta_rad = hal::wrap_angle(robot.theta_rad - (p + off));
    const auto obs = world.see(robot, p, index);
    const auto in = obs ? tl::avbsls_input(*obs, p, pole, robot.theta_rad, 0.0) : std::nullopt;
    const auto fix = in ? calibrated.locate(*in) : tl::AvbslsFix{};
    if (!fix.valid) {
      ++no_fix;
      continue;
    }
    const auto plain = uncalibrated.locate(*in);
    if (const auto r = refined.locate(*in); r.valid) {
      bpn_truth.push_back(robot);
      bpn_fixes.push_back(r.estimate.pose);
      sum_sq_bpn += std::pow(std::hypot(r.estimate.pose.x_m - robot.x_m, r.estimate.pose.y_m - robot.y_m), 2);
    }
    truth.push_back(robot);
    fixes.push_back(fix.estimate.pose);
    plain_fixes.push_back(plain.valid ? plain.estimate.pose : hal::Pose2{99.0, 99.0, 0.0});
    const double e = std::hypot(fix.estimate.pose.x_m - robot.x_m, fix.estimate.pose.y_m - robot.y_m);
    sum_sq += e * e;
    const int m = fix.mode == tl::AvbslsMode::near ? 0 : 1;
    mode_sq[m] += e * e;
    ++mode_n[m];
    worst = std::max(worst, e);
    // The position's NEES (2 degrees of freedom; the heading is given, not estimated).
    const auto& c = fix.estimate;
    const double ex = fix.estimate.pose.x_m - robot.x_m, ey = fix.estimate.pose.y_m - robot.y_m;
    const double det = c.cov(0, 0) * c.cov(1, 1) - c.cov(0, 1) * c.cov(0, 1);
    const double nees = (c.cov(1, 1) * ex * ex - 2.0 * c.cov(0, 1) * ex * ey + c.cov(0, 0) * ey * ey) / det;
    sum_nees += nees;
    if (nees < 5.991) ++inside;  // chi-square(2) 95 %
    if (plain.valid)
      sum_sq_plain += std::pow(std::hypot(plain.estimate.pose.x_m - robot.x_m, plain.estimate.pose.y_m - robot.y_m), 2);
  }
  const auto n = static_cast<double>(fixes.size());
  const double accuracy = tl::grid_block_accuracy(world.field(), fixes, truth);
  const double accuracy_plain = tl::grid_block_accuracy(world.field(), plain_fixes, truth);
  std::printf("rendered: %zu fixes of %d poses (%d without: incomplete pole or far), grid-block accuracy %.1f %% "
              "(without eqs 18/19 %.1f %%), RMSE %.1f mm (without %.1f mm), worst %.1f mm\n",
              fixes.size(), tried, no_fix, 100.0 * accuracy, 100.0 * accuracy_plain, 1000.0 * std::sqrt(sum_sq / n),
              1000.0 * std::sqrt(sum_sq_plain / n), 1000.0 * worst);
  std::printf("rendered: position NEES mean %.2f (2 if the default noise of 0.5 px, 0.5 px, 0.3 deg were the whole "
              "error), %.1f %% inside its 95 %% bound\n",
              sum_nees / n, 100.0 * inside / n);
  std::printf("rendered: near mode %d fixes RMSE %.1f mm, mid mode %d fixes RMSE %.1f mm\n", mode_n[0],
              1000.0 * std::sqrt(mode_sq[0] / std::max(1, mode_n[0])), mode_n[1],
              1000.0 * std::sqrt(mode_sq[1] / std::max(1, mode_n[1])));
  std::printf("rendered: with the BPN refinement (trained on the %zu + %zu IBDMS samples): %zu fixes, grid-block "
              "accuracy %.1f %%, RMSE %.1f mm\n",
              h.size(), v.size(), bpn_fixes.size(), 100.0 * tl::grid_block_accuracy(world.field(), bpn_fixes, bpn_truth),
              1000.0 * std::sqrt(sum_sq_bpn / static_cast<double>(std::max<std::size_t>(1, bpn_fixes.size()))));
  EXPECT_GT(n, 150.0);
  EXPECT_GT(mode_n[0], 30);
  EXPECT_GT(mode_n[1], 30);
  EXPECT_GT(accuracy, 0.8);  // measured 86.6 %; the paper reports 92.3 % with its BPN (Table 7)
  EXPECT_GT(accuracy, accuracy_plain) << "the eq 18/19 tables must help";
}

// --- the method in the robot -------------------------------------------------------------

namespace {

// The pinhole's fix of a pole, as the robot's localization task gives it to the method: a
// frame's percepts with the pole whole, odometry steps that turned the robot after the frame
// was exposed, and the estimate (or the compass) at the newest step.
class AvbslsMethodCase {
 public:
  AvbslsMethodCase()
      : board_(touchline::boards::load_board(std::string(TOUCHLINE_SOURCE_DIR) + "/boards/sim-avbsls.toml")),
        avbsls_(tl::load_avbsls_tables(temp_file("method_pinhole", pinhole_tables_text())), pinhole_camera(),
                default_noise()),
        steps_(std::chrono::milliseconds(20)) {
    // Exposed at 100 ms; the robot then turns left 10 degrees by 200 ms.
    steps_.add(increment(0, 0.0), robot_);
    for (int t = 20; t <= 200; t += 20) {
      const double turned = t > 100 ? hal::deg_to_rad(2.0) : 0.0;
      heading_now_ = hal::wrap_angle(heading_now_ + turned);
      steps_.add(increment(t, turned), {robot_.x_m, robot_.y_m, heading_now_});
    }
    const auto in = measure(robot_, pole(), pan_);
    vision::PoleSighting s;
    s.field_index = 0;
    s.observation.found = s.observation.complete = s.observation.f_h_measured = s.observation.f_v_measured = true;
    s.observation.f_h = in.f_h_px;
    s.observation.f_v = in.f_v_px;
    s.observation.centre.x = in.x_c_px;
    percepts_.sequence = 7;
    percepts_.capture_time = ms(100);
    percepts_.outcome = vision::FrameOutcome::processed;
    percepts_.head = {pan_, 0.0};
    percepts_.poles[0] = s;
    percepts_.pole_count = 1;
    estimate_.pose = {robot_.x_m, robot_.y_m, heading_now_};
    estimate_.covariance = {1e-4, 0, 0, 0, 1e-4, 0, 0, 0, 1e-4};
  }

  const field::Field& field() const { return board_.field.model; }
  field::Point2 pole() const { return board_.field.model.poles[0].position; }
  const hal::Pose2& robot() const { return robot_; }
  tl::Avbsls avbsls() const { return avbsls_; }
  vision::Percepts& percepts() { return percepts_; }

  tl::MethodInputs inputs() const {
    tl::MethodInputs in;
    in.now = ms(200);
    in.percepts = &percepts_;
    in.estimate = &estimate_;
    in.estimate_stamp = ms(200);
    in.odometry = &steps_;
    return in;
  }

 private:
  static hal::Timestamp ms(int t) { return hal::Timestamp::from_ns(std::int64_t{t} * 1'000'000); }
  static tl::OdometryIncrement increment(int t_ms, double dtheta) {
    tl::OdometryIncrement u;
    u.stamp = ms(t_ms);
    u.dtheta_rad = dtheta;
    return u;
  }

  touchline::boards::Board board_;
  tl::Avbsls avbsls_;
  tl::OdometrySteps steps_;
  hal::Pose2 robot_{0.4, 0.9, hal::deg_to_rad(80.0)};  // 1.5 m below pole 0, facing it
  double heading_now_ = hal::deg_to_rad(80.0);
  double pan_ = hal::deg_to_rad(5.0);
  vision::Percepts percepts_;
  tl::PoseEstimate estimate_;
};

}  // namespace

TEST(AvbslsMethod, FixesAFrameWithTheHeadingItsCameraHadWhenItWasExposed) {
  AvbslsMethodCase c;
  tl::AvbslsMethod method(c.avbsls(), c.field(), {tl::AvbslsMethodConfig::Heading::estimate});
  const auto before = touchline::testing::heap_allocations();
  const tl::PoseFix fix = method.locate(c.inputs());
  EXPECT_EQ(touchline::testing::heap_allocations() - before, 0u);
  ASSERT_TRUE(fix.valid()) << tl::describe(fix.status);
  EXPECT_EQ(fix.method, tl::FixMethod::avbsls);
  EXPECT_EQ(fix.stamp, c.percepts().capture_time);
  // The estimate is 10 degrees further on: given as is, the fix would be 26 cm off.
  EXPECT_NEAR(fix.estimate.pose.x_m, c.robot().x_m, 1e-3);
  EXPECT_NEAR(fix.estimate.pose.y_m, c.robot().y_m, 1e-3);
  EXPECT_NEAR(fix.estimate.pose.theta_rad, c.robot().theta_rad, 1e-9);
  // The same frame again is still a frame to the method (the task gives each frame once).
  EXPECT_TRUE(method.locate(c.inputs()).valid());
}

TEST(AvbslsMethod, ACompassHeadingIsMovedToTheCaptureTooAndItsFloorKept) {
  AvbslsMethodCase c;
  tl::AvbslsMethodConfig config;
  config.heading = tl::AvbslsMethodConfig::Heading::compass;
  config.compass_offset_rad = hal::deg_to_rad(30.0);
  config.compass_min_std_rad = hal::deg_to_rad(5.0);
  tl::AvbslsMethod method(c.avbsls(), c.field(), config);
  auto in = c.inputs();
  EXPECT_EQ(method.locate(in).status, tl::FixStatus::feature_not_measured);  // no compass yet
  // Read at 160 ms, 6 degrees after the capture; 30 degrees of offset.
  hal::CompassSample compass{hal::wrap_angle(c.robot().theta_rad + hal::deg_to_rad(36.0)), 1e-6,
                             hal::Timestamp::from_ns(160'000'000)};
  in.compass = &compass;
  const auto fix = method.locate(in);
  ASSERT_TRUE(fix.valid());
  EXPECT_NEAR(fix.estimate.pose.theta_rad, c.robot().theta_rad, 1e-9);
  EXPECT_NEAR(fix.estimate.pose.x_m, c.robot().x_m, 1e-3);
  EXPECT_NEAR(std::sqrt(fix.estimate.cov(2, 2)), hal::deg_to_rad(5.0), 1e-9);
}

TEST(AvbslsMethod, MeasuresOnlyAStillCameraAndAWholePole) {
  AvbslsMethodCase c;
  tl::AvbslsMethod method(c.avbsls(), c.field(), {tl::AvbslsMethodConfig::Heading::estimate});
  c.percepts().head_pan_rate_rad_s = hal::deg_to_rad(25.0);  // the head still panning: smeared
  EXPECT_EQ(method.locate(c.inputs()).status, tl::FixStatus::feature_not_measured);
  c.percepts().head_pan_rate_rad_s = hal::deg_to_rad(15.0);
  EXPECT_TRUE(method.locate(c.inputs()).valid());
  // The body turning (the odometry) counts too: exposed at 150 ms, it turned 2 degrees in 20 ms.
  c.percepts().head_pan_rate_rad_s = 0.0;
  c.percepts().capture_time = hal::Timestamp::from_ns(150'000'000);
  EXPECT_EQ(method.locate(c.inputs()).status, tl::FixStatus::feature_not_measured);
  c.percepts().capture_time = hal::Timestamp::from_ns(100'000'000);
  // A pole cut by the frame is nothing to measure: not even an attempt.
  c.percepts().poles[0].observation.complete = false;
  EXPECT_EQ(method.locate(c.inputs()).status, tl::FixStatus::no_measurement);
  auto in = c.inputs();
  in.percepts = nullptr;
  EXPECT_EQ(method.locate(in).status, tl::FixStatus::no_measurement);
}

TEST(AvbslsMethod, FusesItsRangeFromTheRobotsCentreNotItsBorrowedHeading) {
  AvbslsMethodCase c;
  tl::AvbslsMethod method(c.avbsls(), c.field(), {tl::AvbslsMethodConfig::Heading::estimate});
  const auto fix = method.locate(c.inputs());
  ASSERT_TRUE(fix.valid());
  tl::RobotLocalizerConfig config;
  config.start.pose = c.robot();
  config.start.covariance = {0.04, 0, 0, 0, 0.04, 0, 0, 0, 1e-4};
  tl::RobotLocalizer localizer(config, c.field());
  tl::OdometrySteps steps(std::chrono::milliseconds(20));
  tl::OdometryIncrement u;
  steps.add(u, c.robot());
  for (int t = 20; t <= 200; t += 20) {
    u.stamp = hal::Timestamp::from_ns(std::int64_t{t} * 1'000'000);
    steps.add(u, c.robot());
  }
  localizer.add_odometry(steps);
  const double heading_var = localizer.estimate().cov(2, 2);
  const double range_var_before = localizer.estimate().cov(1, 1);  // the pole is straight up +y
  method.fuse(localizer, fix);
  EXPECT_EQ(localizer.counters().fixes.accepted, 1u);
  EXPECT_NEAR(localizer.estimate().pose.y_m, c.robot().y_m, 2e-3);
  EXPECT_LT(localizer.estimate().cov(1, 1), range_var_before / 10.0);  // the range is known now ...
  EXPECT_NEAR(localizer.estimate().cov(2, 2), heading_var, heading_var * 0.05);  // ... not the heading
}

// The camera's [ibdms] table: both sets of lines, and each error naming the file and line.
TEST(Avbsls, TheCameraTableReadsEitherLinesAndNamesWhatIsWrong) {
  const std::string good =
      "[ibdms]\nframe = [320, 240]\nwidth_cm = 20.0\nheight_cm = 60.0\ncot_half_theta_h = 2.0\ncot_half_theta_v = 2.5\n"
      "d_op_cm = 3.0\nfit_cot_half_theta_h = 1.75\nfit_d_op_h_cm = -1.0\nfit_cot_half_theta_v = 2.3\nfit_d_op_v_cm = 2.0\n";
  const auto pairs = tl::load_avbsls_camera(temp_file("camera", good), tl::IbdmsLines::pair_averages, 0.05);
  EXPECT_DOUBLE_EQ(pairs.horizontal.cot_half_angle, 2.0);
  EXPECT_DOUBLE_EQ(pairs.horizontal.d_op_cm, 3.0);
  EXPECT_DOUBLE_EQ(pairs.vertical.d_op_cm, 3.0);  // eq 7: one D_OP for both
  EXPECT_DOUBLE_EQ(pairs.vertical.frame_px, 240.0);
  EXPECT_DOUBLE_EQ(pairs.vertical.object_cm, 60.0);
  EXPECT_NEAR(pairs.horizontal.angle_rad, 2.0 * std::atan(0.5), 1e-12);
  EXPECT_DOUBLE_EQ(pairs.forward_m, 0.05);
  const auto fit = tl::load_avbsls_camera(temp_file("camera", good), tl::IbdmsLines::least_squares, 0.0);
  EXPECT_DOUBLE_EQ(fit.horizontal.cot_half_angle, 1.75);
  EXPECT_DOUBLE_EQ(fit.horizontal.d_op_cm, -1.0);
  EXPECT_DOUBLE_EQ(fit.vertical.d_op_cm, 2.0);
  const auto error = [](const std::string& name, const std::string& text, tl::IbdmsLines lines) {
    const auto path = temp_file(name, text);
    try {
      (void)tl::load_avbsls_camera(path, lines, 0.0);
    } catch (const std::runtime_error& e) {
      return std::string(e.what()).substr(path.size());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error("no_ibdms", "[modes]\nnear_max_cm = 190.0\n", tl::IbdmsLines::pair_averages),
            ":1: [ibdms]: expected the camera's IBDMS table, found nothing");
  EXPECT_EQ(error("frame", "[ibdms]\nframe = [320]\n", tl::IbdmsLines::pair_averages),
            ":2: ibdms.frame: expected [width, height] in pixels, both positive");
  std::string negative = good;
  negative.replace(negative.find("cot_half_theta_h = 2.0"), 22, "cot_half_theta_h = -2.0");
  EXPECT_EQ(error("negative", negative, tl::IbdmsLines::pair_averages),
            ":5: ibdms.cot_half_theta_h: expected cot(theta / 2) > 0");
  EXPECT_EQ(error("no_fit", good.substr(0, good.find("fit_")), tl::IbdmsLines::least_squares),
            ":1: ibdms: no fit_cot_half_theta_h (expected a number)");
}
