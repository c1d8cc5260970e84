// ERSOW self-location (paper 001): two recognised L corners in the omnidirectional image give
// the robot's pose (eqs. 1-15). Exact geometry on the msl-ersow field through the mirror model
// and the paper's straight line, both sides of the corners' line; pixel noise against the
// propagated covariance (NEES); the paper's line (eq. 3) against the better fits on distances
// the sim-ersow mirror makes; every refusal; no allocation.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "heap_counter.hpp"
#include "vision_frames.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/omni_camera.hpp"
#include "touchline/boards/vision_config.hpp"
#include "touchline/localization/ersow.hpp"
#include "touchline/localization/ersow_method.hpp"
#include "touchline/localization/fusing_filter.hpp"
#include "touchline/localization/geometry.hpp"
#include "touchline/mocks/scene_renderer.hpp"
#include "touchline/vision/colour_space.hpp"
#include "touchline/vision/l_corner.hpp"
#include "touchline/vision/omni_floor_view.hpp"
#include "touchline/vision/omni_ground_model.hpp"
#include "touchline/vision/radial_distance_fit.hpp"

namespace hal = touchline::hal;
namespace loc = touchline::localization;
namespace field = touchline::field;
namespace vision = touchline::vision;
namespace mocks = touchline::mocks;

namespace {
constexpr double kMm = 0.001;
constexpr double kDeg = std::numbers::pi / 180.0;
const hal::Timestamp kStamp = hal::Timestamp::from_seconds(7.5);
// The noise the exact tests declare, and their set-up: the refusal of triangles too flat for
// the declared noise (ErsowConfig::max_relative_height_std) is off, so that the geometry is
// tested down to min_angle_rad from flat.
constexpr double kExactStdPx = 0.05;
loc::ErsowConfig exact_config() {
  loc::ErsowConfig c;
  c.max_relative_height_std = std::numeric_limits<double>::infinity();
  return c;
}

const field::Field& ersow_field() {
  static const field::Field f = touchline::boards::load_field(TOUCHLINE_SOURCE_DIR "/boards/fields/msl-ersow.toml");
  return f;
}

const touchline::boards::OmniCameraModel& camera() {
  static const auto c =
      touchline::boards::omni_camera_model(
          touchline::boards::load_board(TOUCHLINE_SOURCE_DIR "/boards/sim-ersow.toml"));
  return c;
}

const vision::OmniGroundModel& mirror() {
  static const vision::OmniGroundModel m(camera().intrinsics, camera().viewpoint_height_m);
  return m;
}

// The field's corners by id (the file's order: L+x+y, L+x-y, L-x+y, L-x-y).
std::size_t corner(const std::string& id) {
  const auto& cs = ersow_field().corners;
  for (std::size_t i = 0; i < cs.size(); ++i)
    if (cs[i].id == id) return i;
  ADD_FAILURE() << "no corner " << id;
  return 0;
}

Eigen::Vector2d corner_position(std::size_t index) {
  const auto& p = ersow_field().corners[index].position;
  return {p[0], p[1]};
}

// A corner's distance and bearing (robot frame) from `robot`.
struct Seen {
  double distance_m, bearing_rad;
};
Seen seen_from(const hal::Pose2& robot, const Eigen::Vector2d& c) {
  const Eigen::Vector2d to = c - Eigen::Vector2d(robot.x_m, robot.y_m);
  return {to.norm(), hal::wrap_angle(std::atan2(to.y(), to.x()) - robot.theta_rad)};
}

// The pixel (relative to the mirror centre) of a corner at `bearing` and pixel radius `r`:
// u is the robot's left, v its back, so bearing = atan2(u, -v).
loc::LCornerSighting at_radius(std::size_t index, double r, double bearing, double std_px) {
  return loc::l_corner_sighting(ersow_field(), index, r * std::sin(bearing), -r * std::cos(bearing), std_px).value();
}

// The sighting the true camera makes: the floor point projected through the sim-ersow
// board's unified mirror model (camera frame: x the robot's left, y its back, z down).
std::optional<loc::LCornerSighting> projected(const hal::Pose2& robot, std::size_t index, double std_px) {
  const Seen s = seen_from(robot, corner_position(index));
  const double ahead = s.distance_m * std::cos(s.bearing_rad), left = s.distance_m * std::sin(s.bearing_rad);
  const auto px = hal::project(camera().intrinsics, {left, -ahead, camera().viewpoint_height_m});
  if (!px) return std::nullopt;
  return loc::l_corner_sighting(ersow_field(), index, (*px)[0] - camera().intrinsics.cx,
                                (*px)[1] - camera().intrinsics.cy, std_px);
}

// The angle the two corners subtend at the robot.
double subtended(const hal::Pose2& robot, std::size_t a, std::size_t b) {
  const Seen sa = seen_from(robot, corner_position(a)), sb = seen_from(robot, corner_position(b));
  return std::abs(hal::wrap_angle(sb.bearing_rad - sa.bearing_rad));
}

// A random pose near the goal at +x or -x (both sides of its line C: in front of it and in
// the goal area behind it, out to the carpet's edge), with both corners `near` to `far` away
// and subtending `min_angle` to 180 - `min_angle`.
struct Station {
  hal::Pose2 pose;
  std::size_t a, b;
};
Station random_station(std::mt19937_64& rng, double near, double far, double min_angle) {
  std::uniform_real_distribution<double> ux(4.0, 10.0), uy(-4.5, 4.5), uth(-std::numbers::pi, std::numbers::pi);
  std::uniform_int_distribution<int> coin(0, 1);
  for (;;) {
    const bool east = coin(rng) == 1;
    const hal::Pose2 p{east ? ux(rng) : -ux(rng), uy(rng), uth(rng)};
    std::size_t a = corner(east ? "L+x+y" : "L-x+y"), b = corner(east ? "L+x-y" : "L-x-y");
    if (coin(rng) == 1) std::swap(a, b);  // either corner first
    const double da = seen_from(p, corner_position(a)).distance_m, db = seen_from(p, corner_position(b)).distance_m;
    const double alpha = subtended(p, a, b);
    if (da < near || da > far || db < near || db > far || alpha < min_angle || alpha > std::numbers::pi - min_angle)
      continue;
    return {p, a, b};
  }
}

// Which side of its corners' line C a pose is: beyond it towards the goal line, or in front.
bool behind_line(const hal::Pose2& p) { return std::abs(p.x_m) > 8.25; }

struct Errors {
  double position_m, heading_rad;
};
Errors errors(const loc::PoseFix& f, const hal::Pose2& truth) {
  return {std::hypot(f.estimate.pose.x_m - truth.x_m, f.estimate.pose.y_m - truth.y_m),
          std::abs(hal::wrap_angle(f.estimate.pose.theta_rad - truth.theta_rad))};
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Exact geometry.

TEST(Ersow, ExactPixelsThroughTheMirrorModelGiveThePose) {
  // Pixels made by the mirror model's inverse (vision::OmniGroundModel::radius_px); corners
  // 0.3 to 5 m away, the triangle at least 6 degrees from flat. Measured: worst 0.03 mm and
  // 2e-5 degrees (the model's tables, 0.25 px a step).
  const loc::MirrorRadialRange range(mirror());
  std::mt19937_64 rng(11);
  double worst_m = 0.0, worst_rad = 0.0;
  int behind = 0, in_front = 0, left = 0, right = 0;
  for (int i = 0; i < 3000; ++i) {
    const Station s = random_station(rng, 0.3, 5.0, 6.0 * kDeg);
    const Seen sa = seen_from(s.pose, corner_position(s.a)), sb = seen_from(s.pose, corner_position(s.b));
    const auto a = at_radius(s.a, mirror().radius_px(sa.distance_m).value(), sa.bearing_rad, kExactStdPx);
    const auto b = at_radius(s.b, mirror().radius_px(sb.distance_m).value(), sb.bearing_rad, kExactStdPx);
    loc::ErsowSteps steps;
    const auto f = loc::ersow_fix(a, b, range, kStamp, exact_config(), &steps);
    ASSERT_TRUE(f.valid()) << loc::describe(f.status) << " at " << s.pose.x_m << ", " << s.pose.y_m;
    EXPECT_EQ(f.method, loc::FixMethod::ersow);
    EXPECT_EQ(f.stamp, kStamp);
    EXPECT_EQ(f.landmarks, 2);
    EXPECT_TRUE(loc::is_covariance(loc::covariance_matrix(f.estimate)));
    const Errors e = errors(f, s.pose);
    EXPECT_LT(e.position_m, kMm) << s.pose.x_m << ", " << s.pose.y_m;
    EXPECT_LT(e.heading_rad, 0.1 * kDeg) << s.pose.x_m << ", " << s.pose.y_m;
    worst_m = std::max(worst_m, e.position_m);
    worst_rad = std::max(worst_rad, e.heading_rad);

    // The paper's intermediate quantities against the truth.
    const Eigen::Vector2d pa = corner_position(s.a), pb = corner_position(s.b), mid = 0.5 * (pa + pb);
    const Eigen::Vector2d robot(s.pose.x_m, s.pose.y_m);
    EXPECT_NEAR(steps.baseline_m, 3.0, 1e-12);  // the paper's line C
    EXPECT_NEAR(steps.alpha_rad, subtended(s.pose, s.a, s.b), 2e-4);               // eq. 4
    EXPECT_NEAR(steps.h_c_m, (mid - robot).norm(), 1e-4);                          // eq. 5
    const Eigen::Vector2d ca = pa - mid, cr = robot - mid;
    EXPECT_NEAR(steps.theta2_rad, std::acos(ca.dot(cr) / (ca.norm() * cr.norm())), 1e-4);  // eq. 7
    EXPECT_NEAR(steps.theta2_rad + steps.beta2_rad, std::numbers::pi, 1e-12);      // eq. 8
    EXPECT_NEAR(hal::wrap_angle(steps.beta_rad - seen_from(s.pose, mid).bearing_rad), 0.0, 1e-5);  // eq. 9
    const Eigen::Vector2d e_ab = (pb - pa).normalized();
    const double cross = e_ab.x() * (robot - pa).y() - e_ab.y() * (robot - pa).x();
    EXPECT_NEAR(steps.height_m, std::abs(cross), 1e-4);                            // eqs. 11-12
    EXPECT_NEAR(steps.along_m, e_ab.dot(robot - pa), 1e-4);                        // eq. 13, signed
    EXPECT_EQ(steps.side, cross > 0 ? 1 : -1);
    (behind_line(s.pose) ? behind : in_front)++;
    (steps.side > 0 ? left : right)++;
  }
  std::printf("  3000 poses (%d behind line C, %d in front; %d left of A->B, %d right): worst %.3g mm, %.3g deg\n",
              behind, in_front, left, right, worst_m / kMm, worst_rad / kDeg);
  EXPECT_GT(behind, 300);
  EXPECT_GT(in_front, 300);
  EXPECT_GT(left, 300);
  EXPECT_GT(right, 300);
}

TEST(Ersow, ExactPixelsThroughThePapersLineGiveThePose) {
  // Eq. 3 as a camera whose radius really is linear in the distance (d = 0.05 m + 12 mm/px):
  // the chain is exact with it too, and the feet of the heights fall on both sides of A
  // (p < 0, where eq. 13's square root loses the sign). Measured: worst 1e-12 m.
  const loc::LinearRadialRange line(0.05, 0.012, 5.0, 300.0);
  std::mt19937_64 rng(12);
  double worst_m = 0.0, worst_rad = 0.0;
  int negative_p = 0;
  for (int i = 0; i < 3000; ++i) {
    const Station s = random_station(rng, 0.3, 3.5, 6.0 * kDeg);
    const Seen sa = seen_from(s.pose, corner_position(s.a)), sb = seen_from(s.pose, corner_position(s.b));
    const auto a = at_radius(s.a, line.radius_px(sa.distance_m).value(), sa.bearing_rad, kExactStdPx);
    const auto b = at_radius(s.b, line.radius_px(sb.distance_m).value(), sb.bearing_rad, kExactStdPx);
    loc::ErsowSteps steps;
    const auto f = loc::ersow_fix(a, b, line, kStamp, exact_config(), &steps);
    ASSERT_TRUE(f.valid()) << loc::describe(f.status);
    const Errors e = errors(f, s.pose);
    EXPECT_LT(e.position_m, kMm);
    EXPECT_LT(e.heading_rad, 0.1 * kDeg);
    worst_m = std::max(worst_m, e.position_m);
    worst_rad = std::max(worst_rad, e.heading_rad);
    negative_p += steps.along_m < 0.0;
  }
  std::printf("  3000 poses, %d with the foot beyond A: worst %.3g mm, %.3g deg\n", negative_p, worst_m / kMm,
              worst_rad / kDeg);
  EXPECT_GT(negative_p, 100);
}

TEST(Ersow, ThePapersOwnStationsAreRecovered) {
  // Table III's real positions (cm) on the paper's field, whose line C runs along x with the
  // robot on its +y side (eqs. 14-15: y = y_L2 - t, x = x_L1 + p, in its frame). Placed here in
  // front of the +x goal: the paper's (x, y) becomes (8.25 - (y - y_line), x - x_C) with the
  // line at y = 850 cm and C at x = 300 cm (an assumed layout: the paper gives neither).
  const loc::MirrorRadialRange range(mirror());
  const std::array<std::array<double, 2>, 10> table3{{{250, 733}, {250, 784}, {268, 725}, {275, 740}, {285, 715},
                                                       {305, 790}, {325, 795}, {340, 745}, {345, 760}, {360, 716}}};
  for (const auto& t : table3) {
    const hal::Pose2 p{8.25 - (850.0 - t[1]) / 100.0, (t[0] - 300.0) / 100.0, 0.3};
    const std::size_t ia = corner("L+x-y"), ib = corner("L+x+y");
    const Seen sa = seen_from(p, corner_position(ia)), sb = seen_from(p, corner_position(ib));
    const auto f =
        loc::ersow_fix(at_radius(ia, mirror().radius_px(sa.distance_m).value(), sa.bearing_rad, kExactStdPx),
                       at_radius(ib, mirror().radius_px(sb.distance_m).value(), sb.bearing_rad, kExactStdPx), range,
                       kStamp);
    ASSERT_TRUE(f.valid()) << loc::describe(f.status);
    EXPECT_LT(errors(f, p).position_m, kMm);
    EXPECT_LT(errors(f, p).heading_rad, 0.1 * kDeg);
  }
}

// ---------------------------------------------------------------------------------------
// Noise: the covariance against the errors.

namespace {
struct NeesRun {
  int fixes = 0;
  double mean_nees = 0.0, mean_position_nees = 0.0, inside95 = 0.0;
  double position_rmse_m = 0.0, heading_rmse_rad = 0.0;
};

// `trials` stations, each corner's true pixel (through the camera's projection) with
// Gaussian noise of `noise_px` on u and v; the fix is told `told_px`.
NeesRun nees_run(int trials, double noise_px, double told_px, std::uint64_t seed, double near, double far,
                 double min_angle, const loc::ErsowConfig& config = {}) {
  const loc::MirrorRadialRange range(mirror());
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_px);
  NeesRun r;
  const double bound95 = loc::chi2_quantile(0.95, 3);
  double se_pos = 0.0, se_head = 0.0;
  for (int i = 0; i < trials; ++i) {
    const Station s = random_station(rng, near, far, min_angle);
    auto a = projected(s.pose, s.a, told_px).value();
    auto b = projected(s.pose, s.b, told_px).value();
    a.u_px += noise(rng);
    a.v_px += noise(rng);
    b.u_px += noise(rng);
    b.v_px += noise(rng);
    const auto f = loc::ersow_fix(a, b, range, kStamp, config);
    if (!f.valid()) continue;
    ++r.fixes;
    const double n = loc::pose_nees(f.estimate, s.pose);
    r.mean_nees += n;
    r.mean_position_nees += loc::position_nees(f.estimate, s.pose);
    r.inside95 += n <= bound95;
    const Errors e = errors(f, s.pose);
    se_pos += e.position_m * e.position_m;
    se_head += e.heading_rad * e.heading_rad;
  }
  r.mean_nees /= r.fixes;
  r.mean_position_nees /= r.fixes;
  r.inside95 /= r.fixes;
  r.position_rmse_m = std::sqrt(se_pos / r.fixes);
  r.heading_rmse_rad = std::sqrt(se_head / r.fixes);
  return r;
}

// The two-sided 99.9% band of the mean of n chi-square(k) values.
std::array<double, 2> mean_band(int n, int k) {
  return {loc::chi2_quantile(0.0005, n * k) / n, loc::chi2_quantile(0.9995, n * k) / n};
}
}  // namespace

TEST(Ersow, SmallPixelNoiseMatchesTheCovariance) {
  // 0.1 px of noise on each coordinate of both corners (the camera's true projection, the fix
  // through the mirror model), corners 0.4 to 3 m away (the paper detects them up to 2.6 m),
  // the triangle at least 20 degrees from flat: where the linearisation holds, the NEES is
  // within the chi-square band of its mean. Measured: mean 2.955, position 1.926, 95.6% inside,
  // RMSE 5.1 mm and 0.15 deg.
  const int trials = 3000;
  const NeesRun r = nees_run(trials, 0.1, 0.1, 21, 0.4, 3.0, 20.0 * kDeg);
  const auto band3 = mean_band(r.fixes, 3), band2 = mean_band(r.fixes, 2);
  const double binom = std::sqrt(0.95 * 0.05 / r.fixes);
  std::printf("  0.1 px, %d fixes: mean NEES %.3f (band %.3f .. %.3f), position NEES %.3f (band %.3f .. %.3f), "
              "inside the 95%% bound %.3f; RMSE %.1f mm, %.3f deg\n",
              r.fixes, r.mean_nees, band3[0], band3[1], r.mean_position_nees, band2[0], band2[1], r.inside95,
              r.position_rmse_m / kMm, r.heading_rmse_rad / kDeg);
  EXPECT_EQ(r.fixes, trials);
  EXPECT_GT(r.mean_nees, band3[0]);
  EXPECT_LT(r.mean_nees, band3[1]);
  EXPECT_GT(r.mean_position_nees, band2[0]);
  EXPECT_LT(r.mean_position_nees, band2[1]);
  EXPECT_NEAR(r.inside95, 0.95, 4.0 * binom);

  // The test can fail: the same noise with the fix told half of it is far out of the band.
  const NeesRun half = nees_run(1000, 0.1, 0.05, 22, 0.4, 3.0, 20.0 * kDeg);
  std::printf("  told half the noise: mean NEES %.2f\n", half.mean_nees);
  EXPECT_GT(half.mean_nees, mean_band(half.fixes, 3)[1]);
}

TEST(Ersow, PixelNoiseOfADetectorMatchesTheCovarianceClosely) {
  // 0.5 and 1 px, the same area. Heron's height is a square root and the heading goes
  // through the direction from C to the robot, so the errors' tails grow faster than the
  // linearisation says: the mean NEES runs up to a few percent above 3 (fixes whose height is
  // uncertain beyond max_relative_height_std are refused, which keeps it there; other seeds
  // gave 3.02-3.16 at 0.5 px and 3.10-3.26 at 1 px). Measured here: 0.5 px: 3.02, position
  // 1.94, 95.1% inside, RMSE 24.8 mm and 0.59 deg, 2.6% refused; 1 px: 3.10, position 1.96,
  // 94.7%, RMSE 48.8 mm and 0.90 deg, 8% refused.
  for (const double px : {0.5, 1.0}) {
    const int trials = 3000;
    const NeesRun r = nees_run(trials, px, px, 21, 0.4, 3.0, 20.0 * kDeg);
    const auto band3 = mean_band(r.fixes, 3), band2 = mean_band(r.fixes, 2);
    std::printf("  %.1f px, %d fixes of %d: mean NEES %.3f (band %.3f .. %.3f), position NEES %.3f (band %.3f .. "
                "%.3f), inside the 95%% bound %.3f; RMSE %.1f mm, %.3f deg\n",
                px, r.fixes, trials, r.mean_nees, band3[0], band3[1], r.mean_position_nees, band2[0], band2[1],
                r.inside95, r.position_rmse_m / kMm, r.heading_rmse_rad / kDeg);
    EXPECT_GT(r.fixes, 0.85 * trials);
    EXPECT_NEAR(r.mean_nees, 3.0, 0.25);
    EXPECT_GT(r.mean_position_nees, band2[0]);
    EXPECT_LT(r.mean_position_nees, band2[1]);
    EXPECT_NEAR(r.inside95, 0.95, 0.02);
  }
}

TEST(Ersow, PixelNoiseOverTheWholeRange) {
  // Out to 5 m (the paper's camera sees lines that far) and down to 10 degrees from flat:
  // 0.5 px. Here the linearisation is poorer still: reported, and asserted within 17% of 3.
  // Measured: 3.34, position 2.25, 92.7% inside, RMSE 78 mm and 1.2 deg; 11% refused.
  const NeesRun r = nees_run(3000, 0.5, 0.5, 23, 0.3, 5.0, 10.0 * kDeg);
  std::printf("  %d fixes out to 5 m: mean NEES %.3f, position NEES %.3f, inside 95%% %.3f; RMSE %.1f mm, %.3f deg\n",
              r.fixes, r.mean_nees, r.mean_position_nees, r.inside95, r.position_rmse_m / kMm,
              r.heading_rmse_rad / kDeg);
  EXPECT_NEAR(r.mean_nees, 3.0, 0.5);
  EXPECT_NEAR(r.inside95, 0.95, 0.04);
}

// ---------------------------------------------------------------------------------------
// Eq. 3's line against the better fits.

namespace {
// Calibration samples as the paper took them (sec. III.B, Table II: every 20 cm from 40 to
// 260 cm), four bearings each, the radius measured through the camera's projection with
// 0.3 px of noise.
std::vector<vision::RadialSample> calibration_samples() {
  std::mt19937_64 rng(31);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<vision::RadialSample> s;
  for (int cm = 40; cm <= 260; cm += 20) {
    for (int k = 0; k < 4; ++k) {
      const double d = cm / 100.0, az = 0.4 + k * std::numbers::pi / 2;
      const auto px =
          hal::project(camera().intrinsics, {d * std::cos(az), d * std::sin(az), camera().viewpoint_height_m}).value();
      s.push_back({std::hypot(px[0] - camera().intrinsics.cx, px[1] - camera().intrinsics.cy) + noise(rng), d});
    }
  }
  return s;
}

struct Accuracy {
  int fixes = 0, refused = 0;
  double position_rmse_m = 0.0, position_max_m = 0.0, heading_rmse_rad = 0.0, heading_max_rad = 0.0;
};

// Fixes from the camera's exact pixels at `stations` through `range`.
Accuracy accuracy(const std::vector<Station>& stations, const loc::RadialRange& range) {
  Accuracy a;
  double sp = 0.0, sh = 0.0;
  for (const auto& s : stations) {
    const auto f = loc::ersow_fix(projected(s.pose, s.a, kExactStdPx).value(),
                                  projected(s.pose, s.b, kExactStdPx).value(), range, kStamp);
    if (!f.valid()) {
      ++a.refused;
      continue;
    }
    ++a.fixes;
    const Errors e = errors(f, s.pose);
    sp += e.position_m * e.position_m;
    sh += e.heading_rad * e.heading_rad;
    a.position_max_m = std::max(a.position_max_m, e.position_m);
    a.heading_max_rad = std::max(a.heading_max_rad, e.heading_rad);
  }
  a.position_rmse_m = std::sqrt(sp / a.fixes);
  a.heading_rmse_rad = std::sqrt(sh / a.fixes);
  return a;
}

void print(const char* what, const Accuracy& a) {
  std::printf("  %-28s %4d fixes (%d refused): position RMSE %6.1f mm (max %6.1f), heading RMSE %.3f deg (max %.3f)\n",
              what, a.fixes, a.refused, a.position_rmse_m / kMm, a.position_max_m / kMm, a.heading_rmse_rad / kDeg,
              a.heading_max_rad / kDeg);
}
}  // namespace

TEST(Ersow, TheBetterFitBeatsThePapersLine) {
  // Calibrated on the sim-ersow mirror's radii at the paper's distances, then fixes from the
  // camera's exact pixels. Measured: held out, the line 0.279 m, the polynomial 0.010 m, the
  // exponential 0.042 m, the mirror model (height fitted from a nominal 0.5 m) 0.006 m; fixes:
  // the line 297 mm position RMSE (max 680 mm) and 8.4 deg heading, 6% refused (its distances
  // make no triangle); the polynomial 8.4 mm and 0.52 deg; the fitted mirror 7.6 mm and 0.52
  // deg; the true mirror 0.00 mm.
  const auto samples = calibration_samples();
  const auto empirical = vision::RadialDistanceFit::fit(samples);
  const auto nominal = std::make_shared<const vision::OmniGroundModel>(camera().intrinsics, 0.5);  // height unknown
  const auto with_mirror = vision::RadialDistanceFit::fit(samples, {}, nominal);
  const auto* line = empirical.curve(vision::RadialForm::linear);
  ASSERT_NE(line, nullptr);
  for (const auto& c : with_mirror.curves())  // the empirical fit's curves are its first three
    std::printf("  %-20s held-out RMSE %.4f m  %s\n", std::string(vision::radial_form_name(c.form)).c_str(),
                c.heldout_rmse_m, c.describe().c_str());
  EXPECT_NE(empirical.best().form, vision::RadialForm::linear);

  // Stations whose corners are inside the calibrated span (0.45 to 2.55 m), anywhere near
  // either goal, on either side of its line.
  std::mt19937_64 rng(32);
  std::vector<Station> stations;
  for (int i = 0; i < 1000; ++i) stations.push_back(random_station(rng, 0.45, 2.55, 10.0 * kDeg));

  const loc::CurveRadialRange by_line(*line), by_best(empirical.best()), by_model(with_mirror.best());
  const loc::MirrorRadialRange by_mirror(mirror());
  const Accuracy l = accuracy(stations, by_line), b = accuracy(stations, by_best), m = accuracy(stations, by_model),
                 exact = accuracy(stations, by_mirror);
  print("eq. 3 line", l);
  print((std::string("best empirical: ") + std::string(vision::radial_form_name(empirical.best().form))).c_str(), b);
  print((std::string("best with mirror: ") + std::string(vision::radial_form_name(with_mirror.best().form))).c_str(),
        m);
  print("the true mirror model", exact);
  EXPECT_GE(b.fixes, 990);
  EXPECT_GE(l.fixes, 900);  // a line's distances may make no triangle: refused
  EXPECT_LT(b.position_rmse_m, l.position_rmse_m / 5.0);
  EXPECT_LT(m.position_rmse_m, l.position_rmse_m / 5.0);
  EXPECT_LT(b.heading_rmse_rad, l.heading_rmse_rad);
  EXPECT_LT(exact.position_max_m, kMm);
}

// ---------------------------------------------------------------------------------------
// Refusals.

namespace {
// Exact sightings of the +x corners from `robot` through the mirror model.
std::array<loc::LCornerSighting, 2> exact_pair(const hal::Pose2& robot, double std_px = kExactStdPx) {
  const std::size_t ia = corner("L+x+y"), ib = corner("L+x-y");
  const Seen sa = seen_from(robot, corner_position(ia)), sb = seen_from(robot, corner_position(ib));
  return {at_radius(ia, mirror().radius_px(sa.distance_m).value(), sa.bearing_rad, std_px),
          at_radius(ib, mirror().radius_px(sb.distance_m).value(), sb.bearing_rad, std_px)};
}

loc::FixStatus status_of(const loc::LCornerSighting& a, const loc::LCornerSighting& b, const loc::ErsowConfig& c = {}) {
  const auto f = loc::ersow_fix(a, b, loc::MirrorRadialRange(mirror()), kStamp, c);
  if (!f.valid()) {
    // An invalid fix carries no pose, never a NaN.
    EXPECT_EQ(f.estimate.pose.x_m, 0.0);
    EXPECT_EQ(f.estimate.covariance[0], 0.0);
    EXPECT_EQ(f.method, loc::FixMethod::ersow);
    EXPECT_EQ(f.stamp, kStamp);
  }
  return f.status;
}
}  // namespace

TEST(Ersow, BadValuesAreRefused) {
  const auto [a, b] = exact_pair({6.5, 0.4, 0.2});
  ASSERT_EQ(status_of(a, b), loc::FixStatus::ok);
  const double nan = std::nan(""), inf = std::numeric_limits<double>::infinity();
  for (auto mutate : std::vector<void (*)(loc::LCornerSighting&)>{
           [](loc::LCornerSighting& s) { s.u_px = std::nan(""); },
           [](loc::LCornerSighting& s) { s.v_px = std::numeric_limits<double>::infinity(); },
           [](loc::LCornerSighting& s) { s.std_px = -1.0; },
           [](loc::LCornerSighting& s) { s.std_px = std::nan(""); },
           [](loc::LCornerSighting& s) { s.std_px = std::numeric_limits<double>::infinity(); },
           [](loc::LCornerSighting& s) { s.corner.x() = std::nan(""); },
       }) {
    auto x = a, y = b;
    mutate(x);
    EXPECT_EQ(status_of(x, b), loc::FixStatus::bad_measurement);
    mutate(y);
    EXPECT_EQ(status_of(a, y), loc::FixStatus::bad_measurement);
  }
  loc::ErsowConfig c;
  c.range_model_std_m = nan;
  EXPECT_EQ(status_of(a, b, c), loc::FixStatus::bad_measurement);
  (void)inf;
}

TEST(Ersow, TheSameCornerTwiceOrCornersTooCloseAreRefused) {
  const auto [a, b] = exact_pair({6.5, 0.4, 0.2});
  EXPECT_EQ(status_of(a, a), loc::FixStatus::same_landmark_twice);
  auto other_id = b;
  other_id.corner = a.corner;  // another index, the same place
  EXPECT_EQ(status_of(a, other_id), loc::FixStatus::same_landmark_twice);
  auto same_id = b;
  same_id.corner_index = a.corner_index;  // the same corner named with another place
  EXPECT_EQ(status_of(a, same_id), loc::FixStatus::same_landmark_twice);
  auto close = b;
  close.corner = a.corner + Eigen::Vector2d(0.0, -0.4);
  EXPECT_EQ(status_of(a, close), loc::FixStatus::landmarks_too_close);
  loc::ErsowConfig c;
  c.min_baseline_m = 3.5;  // the field's 3 m line refused by a stricter set-up
  EXPECT_EQ(status_of(a, b, c), loc::FixStatus::landmarks_too_close);
  c.min_baseline_m = 2.9;
  EXPECT_EQ(status_of(a, b, c), loc::FixStatus::ok);
}

TEST(Ersow, RadiiTheModelDoesNotAnswerAreRefused) {
  auto [a, b] = exact_pair({6.5, 0.4, 0.2});
  auto inner = a;  // inside the mirror's inner ring: the robot's own reflection
  inner.u_px = 10.0;
  inner.v_px = -10.0;
  EXPECT_EQ(status_of(inner, b), loc::FixStatus::outside_range_model);
  auto centre = b;
  centre.u_px = centre.v_px = 0.0;
  EXPECT_EQ(status_of(a, centre), loc::FixStatus::outside_range_model);
  auto rim = a;  // at the rim, where the ray reaches the horizon
  rim.u_px = 0.0;
  rim.v_px = -camera().intrinsics.outer_radius_px;
  EXPECT_EQ(status_of(rim, b), loc::FixStatus::outside_range_model);
  // The paper's line: no distance at or below zero, none outside its radii.
  const loc::LinearRadialRange line(-0.5, 0.01, 10.0, 300.0);
  auto near = a;
  near.u_px = 0.0;
  near.v_px = -30.0;  // d = -0.2 m
  EXPECT_EQ(loc::ersow_fix(near, b, line, kStamp).status, loc::FixStatus::outside_range_model);
  near.v_px = -301.0;
  EXPECT_EQ(loc::ersow_fix(near, b, line, kStamp).status, loc::FixStatus::outside_range_model);
  EXPECT_FALSE(line.radius_px(-0.6).has_value());
}

TEST(Ersow, FlatTrianglesAreRefused) {
  // On line C between the corners (they are seen 180 degrees apart), on its extension
  // beyond a corner (both at one bearing), and just off it.
  const auto [a0, b0] = exact_pair({8.25, 0.3, 1.0});
  EXPECT_EQ(status_of(a0, b0), loc::FixStatus::degenerate_triangle);
  const auto [a1, b1] = exact_pair({8.25, 2.5, -2.0});
  EXPECT_EQ(status_of(a1, b1), loc::FixStatus::degenerate_triangle);
  // 1.5 m from C, 0.1 m off the line: 7.6 degrees from flat (the default refuses below 5).
  const auto [a2, b2] = exact_pair({8.15, 0.0, 0.0});
  EXPECT_EQ(status_of(a2, b2), loc::FixStatus::ok);
  loc::ErsowConfig strict;
  strict.min_angle_rad = 10.0 * kDeg;
  EXPECT_EQ(status_of(a2, b2, strict), loc::FixStatus::degenerate_triangle);
  // The same place with 1 px of noise declared: Heron's height (0.1 m) would be uncertain by
  // more than 15% of itself, so the linearised covariance cannot be trusted: refused.
  const auto [a3, b3] = exact_pair({8.15, 0.0, 0.0}, 1.0);
  EXPECT_EQ(status_of(a3, b3), loc::FixStatus::ill_conditioned);
  loc::ErsowConfig lax;
  lax.max_relative_height_std = std::numeric_limits<double>::infinity();
  EXPECT_EQ(status_of(a3, b3, lax), loc::FixStatus::ok);
  // 0.5 m off the line, 1 px is fine.
  const auto [a4, b4] = exact_pair({7.75, 0.0, 0.0}, 1.0);
  EXPECT_EQ(status_of(a4, b4), loc::FixStatus::ok);
  // Distances that make no triangle with the 3 m line: both corners seen 1 m away.
  auto [a, b] = exact_pair({6.5, 0.4, 0.2});
  const double r1 = mirror().radius_px(1.0).value();
  for (auto* s : {&a, &b}) {
    const double k = r1 / std::hypot(s->u_px, s->v_px);
    s->u_px *= k;
    s->v_px *= k;
  }
  EXPECT_EQ(status_of(a, b), loc::FixStatus::degenerate_triangle);
}

TEST(Ersow, ACovarianceThatIsNoneIsRefused) {
  auto [a, b] = exact_pair({6.5, 0.4, 0.2});
  a.std_px = 1e160;  // finite, but its variance through the chain overflows
  EXPECT_EQ(status_of(a, b), loc::FixStatus::ill_conditioned);
  // A zero standard deviation is floored (min_pixel_std_px), not a singular covariance.
  a.std_px = b.std_px = 0.0;
  const auto f = loc::ersow_fix(a, b, loc::MirrorRadialRange(mirror()), kStamp);
  ASSERT_TRUE(f.valid());
  EXPECT_GT(f.estimate.cov(0, 0), 0.0);
  EXPECT_GT(f.estimate.cov(2, 2), 0.0);
}

TEST(Ersow, OnlyLCornersOfTheFieldAreSightings) {
  EXPECT_FALSE(loc::l_corner_sighting(ersow_field(), ersow_field().corners.size(), 1.0, 1.0, 1.0).has_value());
  field::Field f = ersow_field();
  f.corners[0].kind = "T";
  EXPECT_FALSE(loc::l_corner_sighting(f, 0, 1.0, 1.0, 1.0).has_value());
  const auto s = loc::l_corner_sighting(ersow_field(), 1, 3.0, -4.0, 0.7).value();
  EXPECT_EQ(s.corner_index, 1);
  EXPECT_EQ(s.corner, corner_position(1));
  EXPECT_EQ(s.u_px, 3.0);
  EXPECT_EQ(s.v_px, -4.0);
  EXPECT_EQ(s.std_px, 0.7);
}

TEST(Ersow, NamesAndDescriptions) {
  EXPECT_EQ(loc::name(loc::FixMethod::ersow), "ersow");
  for (auto s : {loc::FixStatus::same_landmark_twice, loc::FixStatus::landmarks_too_close,
                 loc::FixStatus::degenerate_triangle, loc::FixStatus::outside_range_model})
    EXPECT_NE(loc::describe(s), "unknown status");
}

TEST(Ersow, TheFixDoesNotAllocate) {
  const auto samples = calibration_samples();
  const auto fit = vision::RadialDistanceFit::fit(samples);
  const loc::CurveRadialRange by_curve(fit.best());
  const loc::MirrorRadialRange by_mirror(mirror());
  const loc::LinearRadialRange by_line(0.05, 0.012);
  const auto [a, b] = exact_pair({7.0, 0.5, 0.3});
  loc::ErsowSteps steps;
  const auto before = touchline::testing::heap_allocations();
  int valid = 0, refused = 0;
  for (int i = 0; i < 200; ++i) {
    valid += loc::ersow_fix(a, b, by_mirror, kStamp, {}, &steps).valid();
    valid += loc::ersow_fix(a, b, by_curve, kStamp).valid();
    (void)loc::ersow_fix(a, b, by_line, kStamp);
    refused += !loc::ersow_fix(a, a, by_mirror, kStamp).valid();
  }
  EXPECT_EQ(touchline::testing::heap_allocations(), before);
  EXPECT_EQ(valid, 400);
  EXPECT_EQ(refused, 200);
}

// ---------------------------------------------------------------------------------------
// End to end: corners found in rendered omni frames.

namespace {
// The omni frame the robot sees at `robot` (the sim camera's noise, 2 levels, as YUYV), of the
// field without its goals (MSL goals are white: telling them from lines is not the corner
// detector's job).
std::vector<std::uint8_t> omni_frame(const field::Field& f, const hal::Pose2& robot, std::uint64_t seed) {
  return touchline::testing::omni_yuyv_frame(f, camera().intrinsics, camera().viewpoint_height_m, robot, seed);
}
}  // namespace

TEST(Ersow, CornersFoundInRenderedFramesGiveThePose) {
  // The sim-ersow robot's omni frames of the msl-ersow field at random poses near the east goal
  // (in front of line C and in the goal area behind it) with both of its corners within 2 m
  // (the floor view's tested reach) and the triangle 20 degrees from flat. The corners are
  // found by vision::OmniFloorView and vision::LCornerDetector, turned back into omni pixels,
  // named by the truth (the paper's SSD would name them), and fixed through the mirror model
  // with 1 px declared. Measured: the corners 0.68 px RMS (per coordinate) from their true
  // pixels; 23 of 30 poses fixed, the other 7 within about 0.4 m of line C, where 1 px makes
  // Heron's height too uncertain (ill_conditioned); position RMSE 17.8 mm (max 29.8 mm),
  // heading RMSE 0.39 deg, mean NEES 0.91 (the declared 1 px is above the detector's error).
  const auto board = touchline::boards::load_board(TOUCHLINE_SOURCE_DIR "/boards/sim-ersow.toml");
  const auto table = touchline::boards::vision_table(board);
  field::Field no_goals = ersow_field();
  no_goals.goals.clear();
  const vision::OmniFloorView view(camera().intrinsics, camera().viewpoint_height_m, {300, 0.02});
  vision::ClassImage floor(view.cells(), view.cells());
  vision::LCornerDetector detector(view.cells(), view.cells(), {});
  const auto white = vision::colour_class_named("white").value();
  const loc::MirrorRadialRange range(mirror());
  const std::size_t ia = corner("L+x+y"), ib = corner("L+x-y");

  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> ux(6.6, 8.9), uy(-1.2, 1.2), uth(-std::numbers::pi, std::numbers::pi);
  int fixes = 0, poses = 0, behind = 0, too_flat = 0;
  double se_pos = 0.0, se_head = 0.0, worst_m = 0.0, nees = 0.0, se_px = 0.0;
  while (poses < 30) {
    const hal::Pose2 robot{ux(rng), uy(rng), uth(rng)};
    const double da = seen_from(robot, corner_position(ia)).distance_m;
    const double db = seen_from(robot, corner_position(ib)).distance_m;
    const double alpha = subtended(robot, ia, ib);
    if (da > 2.0 || db > 2.0 || alpha < 20.0 * kDeg || alpha > 160.0 * kDeg) continue;
    ++poses;
    behind += behind_line(robot);
    const auto yuyv = omni_frame(no_goals, robot, static_cast<std::uint64_t>(poses));
    const vision::YuyvView frame(yuyv.data(), camera().intrinsics.width, camera().intrinsics.height,
                                 static_cast<std::size_t>(camera().intrinsics.width) * 2);
    ASSERT_TRUE(view.classify(frame, table, floor));
    std::array<vision::LCorner, 16> found;
    const std::size_t n = detector.find(floor, white, found);
    // Each corner: the detection nearest its true place on the floor, within 10 cm.
    std::array<std::optional<loc::LCornerSighting>, 2> sightings;
    for (int k = 0; k < 2; ++k) {
      const std::size_t index = k == 0 ? ia : ib;
      const Seen truth = seen_from(robot, corner_position(index));
      const double tx = truth.distance_m * std::cos(truth.bearing_rad);
      const double ty = truth.distance_m * std::sin(truth.bearing_rad);
      double best = 0.1;
      for (std::size_t i = 0; i < n; ++i) {
        const auto p = view.floor_point(found[i].position[0], found[i].position[1]);
        const double d = std::hypot(p[0] - tx, p[1] - ty);
        if (d >= best) continue;
        const auto px = view.image_pixel(p[0], p[1]);
        if (!px) continue;
        best = d;
        sightings[static_cast<std::size_t>(k)] = loc::l_corner_sighting(
            ersow_field(), index, (*px)[0] - camera().intrinsics.cx, (*px)[1] - camera().intrinsics.cy, 1.0);
      }
    }
    ASSERT_TRUE(sightings[0] && sightings[1]) << "robot (" << robot.x_m << ", " << robot.y_m << ", " << robot.theta_rad
                                              << "): a corner not found";
    // The detector's own error in the omni image, against the corners' true pixels.
    for (int k = 0; k < 2; ++k) {
      const auto truth = projected(robot, k == 0 ? ia : ib, 1.0).value();
      const auto& seen = *sightings[static_cast<std::size_t>(k)];
      se_px += std::pow(seen.u_px - truth.u_px, 2) + std::pow(seen.v_px - truth.v_px, 2);
    }
    const auto f = loc::ersow_fix(*sightings[0], *sightings[1], range, kStamp);
    if (!f.valid()) {
      // Near line C with 1 px declared, Heron's height is too uncertain for the covariance.
      EXPECT_EQ(f.status, loc::FixStatus::ill_conditioned) << "at (" << robot.x_m << ", " << robot.y_m << ")";
      ++too_flat;
      continue;
    }
    ++fixes;
    const Errors e = errors(f, robot);
    se_pos += e.position_m * e.position_m;
    se_head += e.heading_rad * e.heading_rad;
    worst_m = std::max(worst_m, e.position_m);
    nees += loc::pose_nees(f.estimate, robot);
    EXPECT_LT(e.position_m, 0.05) << "robot (" << robot.x_m << ", " << robot.y_m << ")";
    EXPECT_LT(e.heading_rad, 2.0 * kDeg);
  }
  std::printf("  rendered: corners found %.2f px RMS (per coordinate) from their true pixels; %d of %d poses fixed "
              "(%d behind line C, %d too flat for 1 px): position RMSE %.1f mm (max %.1f), heading RMSE %.3f deg, "
              "mean NEES %.2f\n",
              std::sqrt(se_px / (4.0 * poses)), fixes, poses, behind, too_flat, std::sqrt(se_pos / fixes) / kMm,
              worst_m / kMm, std::sqrt(se_head / fixes) / kDeg, nees / fixes);
  EXPECT_GE(fixes, 2 * poses / 3);
  EXPECT_GT(behind, 0);
  EXPECT_LT(std::sqrt(se_px / (4.0 * poses)), 1.0);  // the declared 1 px is an upper bound
}

TEST(Ersow, TheFusingFilterTakesTheFixes) {
  // A robot standing in front of the east goal, the filter started 0.4 m and 6 degrees off;
  // 100 ERSOW fixes with 0.5 px of pixel noise, 10 ms apart, between odometry steps of nothing. Every valid fix
  // passes the filter's gate, and the estimate ends within 3 of its standard deviations of the
  // truth. Measured: 100 of 100 accepted, final error 3.2 mm and 0.03 deg.
  const hal::Pose2 truth{7.1, 0.4, 2.5};
  const loc::MirrorRadialRange range(mirror());
  loc::FusingFilter filter;
  loc::PoseEstimate start;
  start.pose = {truth.x_m - 0.3, truth.y_m + 0.25, truth.theta_rad + 6.0 * kDeg};
  loc::set_covariance(start, Eigen::Vector3d(0.25, 0.25, 0.05).asDiagonal());
  ASSERT_EQ(filter.reset(start, kStamp), loc::FilterOutcome::accepted);
  std::mt19937_64 rng(51);
  std::normal_distribution<double> noise(0.0, 0.5);
  int accepted = 0;
  for (int i = 0; i < 100; ++i) {
    auto a = projected(truth, corner("L+x+y"), 0.5).value();
    auto b = projected(truth, corner("L+x-y"), 0.5).value();
    a.u_px += noise(rng);
    a.v_px += noise(rng);
    b.u_px += noise(rng);
    b.v_px += noise(rng);
    // The robot stands still: an odometry step of nothing every 10 ms, each fix captured at its end.
    const hal::Timestamp t = hal::Timestamp::from_seconds(7.5 + 0.01 * (i + 1));
    loc::OdometryIncrement still;
    still.stamp = t;
    ASSERT_EQ(filter.predict(still), loc::FilterOutcome::accepted);
    const auto f = loc::ersow_fix(a, b, range, t);
    ASSERT_TRUE(f.valid()) << loc::describe(f.status);
    accepted += filter.update(f) == loc::FilterOutcome::accepted;
  }
  const auto e = filter.estimate();
  std::printf("  filter: %d of 100 fixes accepted, final error %.1f mm, %.3f deg\n", accepted,
              std::hypot(e.pose.x_m - truth.x_m, e.pose.y_m - truth.y_m) / kMm,
              std::abs(hal::wrap_angle(e.pose.theta_rad - truth.theta_rad)) / kDeg);
  EXPECT_GE(accepted, 99);
  EXPECT_LT(std::abs(e.pose.x_m - truth.x_m), 3.0 * std::sqrt(e.cov(0, 0)));
  EXPECT_LT(std::abs(e.pose.y_m - truth.y_m), 3.0 * std::sqrt(e.cov(1, 1)));
  EXPECT_LT(std::abs(hal::wrap_angle(e.pose.theta_rad - truth.theta_rad)), 3.0 * std::sqrt(e.cov(2, 2)));
}

// ---------------------------------------------------------------------------------------
// The method as the robot runs it (ersow_method.hpp): corners named by the prediction.

namespace {
// The omni stage's corner for a floor point seen from `robot`: its exact radius through the
// mirror (eq. 1) and its bearing (eq. 2).
vision::OmniCorner omni_corner(const hal::Pose2& robot, const Eigen::Vector2d& point) {
  const Seen s = seen_from(robot, point);
  vision::OmniCorner c;
  c.radius_px = mirror().radius_px(s.distance_m).value();
  c.bearing_rad = s.bearing_rad;
  c.floor_m = {s.distance_m * std::cos(s.bearing_rad), s.distance_m * std::sin(s.bearing_rad)};
  return c;
}

vision::OmniPercepts omni_frame_of(const hal::Pose2& robot, std::initializer_list<Eigen::Vector2d> points) {
  vision::OmniPercepts p;
  p.sequence = 4;
  p.capture_time = kStamp;
  p.processed = true;
  for (const auto& x : points) p.corners[p.corner_count++] = omni_corner(robot, x);
  return p;
}

loc::PoseEstimate estimate_at(double x, double y, double theta) {
  loc::PoseEstimate e;
  e.pose = {x, y, theta};
  return e;
}

std::shared_ptr<const loc::RadialRange> mirror_range() { return std::make_shared<loc::MirrorRadialRange>(mirror()); }
}  // namespace

TEST(ErsowMethod, NamesTheCornersByTheEstimateAndFixesThePose) {
  // The robot at one of Table III's places; the estimate 0.22 m and 4 degrees off; besides
  // line C's corners, the penalty area's corner (6.75, 1.5 + 1.75), an L the field does not
  // list, and a corner nowhere near one of the field's: neither is named.
  const hal::Pose2 robot{7.15, 0.25, 0.1};
  loc::ErsowMethod method(ersow_field(), mirror_range());
  const auto frame = omni_frame_of(robot, {corner_position(corner("L+x+y")), corner_position(corner("L+x-y")),
                                           Eigen::Vector2d(6.75, 3.25), Eigen::Vector2d(7.5, 0.9)});
  const auto estimate = estimate_at(7.35, 0.15, 0.1 + 4.0 * kDeg);
  loc::MethodInputs in;
  in.omni = &frame;
  in.estimate = &estimate;
  in.now = kStamp + std::chrono::milliseconds(40);
  const auto f = method.locate(in);
  ASSERT_TRUE(f.valid()) << loc::describe(f.status);
  EXPECT_EQ(f.method, loc::FixMethod::ersow);
  EXPECT_EQ(f.stamp, kStamp);  // the frame's capture, not the cycle's
  const Errors e = errors(f, robot);
  EXPECT_LT(e.position_m, 0.002);  // the mirror's table, exactly inverted
  EXPECT_LT(e.heading_rad, 0.1 * kDeg);
  const auto& c = method.counters();
  EXPECT_EQ(c.frames, 1u);
  EXPECT_EQ(c.corners_seen, 4u);
  EXPECT_EQ(c.corners_matched, 2u);
  EXPECT_EQ(c.corners_unmatched, 2u);
  EXPECT_EQ(c.corners_ambiguous, 0u);
  EXPECT_EQ(c.frames_with_pair, 1u);
}

TEST(ErsowMethod, AnEstimateOutsideTheGateNamesNothing) {
  const hal::Pose2 robot{7.15, 0.25, 0.0};
  loc::ErsowMethod method(ersow_field(), mirror_range(), {.gate_m = 0.5});
  const auto frame = omni_frame_of(robot, {corner_position(corner("L+x+y")), corner_position(corner("L+x-y"))});
  const auto estimate = estimate_at(7.15, -0.45, 0.0);  // 0.7 m to the right
  loc::MethodInputs in;
  in.omni = &frame;
  in.estimate = &estimate;
  const auto f = method.locate(in);
  EXPECT_EQ(f.status, loc::FixStatus::too_few_landmarks);
  EXPECT_EQ(method.counters().corners_unmatched, 2u);
  EXPECT_EQ(method.counters().frames_with_pair, 0u);
}

TEST(ErsowMethod, AmbiguousCornersAreNotUsed) {
  const hal::Pose2 robot{7.15, 0.25, 0.0};
  // Two seen corners by the same field corner (one a false L 20 cm from it): neither.
  {
    loc::ErsowMethod method(ersow_field(), mirror_range());
    const auto frame = omni_frame_of(robot, {corner_position(corner("L+x+y")), corner_position(corner("L+x+y")) +
                                                                                   Eigen::Vector2d(-0.2, 0.0),
                                             corner_position(corner("L+x-y"))});
    const auto estimate = estimate_at(robot.x_m, robot.y_m, robot.theta_rad);
    loc::MethodInputs in;
    in.omni = &frame;
    in.estimate = &estimate;
    EXPECT_EQ(method.locate(in).status, loc::FixStatus::too_few_landmarks);
    EXPECT_EQ(method.counters().corners_ambiguous, 2u);
    EXPECT_EQ(method.counters().corners_matched, 1u);
  }
  // A gate wider than half the 3 m between line C's corners: a corner seen midway is near both.
  {
    loc::ErsowMethod method(ersow_field(), mirror_range(), {.gate_m = 1.6});
    const auto frame = omni_frame_of(robot, {Eigen::Vector2d(8.25, 0.0), corner_position(corner("L+x-y"))});
    const auto estimate = estimate_at(robot.x_m, robot.y_m, robot.theta_rad);
    loc::MethodInputs in;
    in.omni = &frame;
    in.estimate = &estimate;
    EXPECT_EQ(method.locate(in).status, loc::FixStatus::too_few_landmarks);
    EXPECT_EQ(method.counters().corners_ambiguous, 1u);  // midway, near both
    EXPECT_EQ(method.counters().corners_matched, 1u);
  }
}

TEST(ErsowMethod, NoNewFrameIsNoAttempt) {
  loc::ErsowMethod method(ersow_field(), mirror_range());
  const auto estimate = estimate_at(7.0, 0.0, 0.0);
  loc::MethodInputs in;
  in.estimate = &estimate;
  EXPECT_EQ(method.locate(in).status, loc::FixStatus::no_measurement);
  vision::OmniPercepts unreadable;  // a frame of another size: processed false
  in.omni = &unreadable;
  EXPECT_EQ(method.locate(in).status, loc::FixStatus::no_measurement);
  EXPECT_EQ(method.counters().frames, 0u);
  EXPECT_THROW(loc::ErsowMethod(ersow_field(), nullptr), std::invalid_argument);
  EXPECT_THROW(loc::ErsowMethod(ersow_field(), mirror_range(), {.gate_m = 0.0}), std::invalid_argument);
  field::Field no_corners = ersow_field();
  no_corners.corners.resize(1);
  EXPECT_THROW(loc::ErsowMethod(no_corners, mirror_range()), std::invalid_argument);
}

TEST(ErsowMethod, LocatingAllocatesNothing) {
  const hal::Pose2 robot{7.35, -0.45, -0.2};
  loc::ErsowMethod method(ersow_field(), mirror_range());
  const auto frame = omni_frame_of(robot, {corner_position(corner("L+x+y")), corner_position(corner("L+x-y")),
                                           Eigen::Vector2d(6.75, -3.25)});
  const auto estimate = estimate_at(7.3, -0.4, -0.2);
  loc::MethodInputs in;
  in.omni = &frame;
  in.estimate = &estimate;
  const auto before = touchline::testing::heap_allocations();
  int valid = 0;
  for (int i = 0; i < 100; ++i) valid += method.locate(in).valid();
  EXPECT_EQ(touchline::testing::heap_allocations(), before);
  EXPECT_EQ(valid, 100);
}
