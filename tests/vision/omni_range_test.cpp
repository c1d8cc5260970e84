// The omnidirectional camera's pixel-radius-to-distance function (issue #8, item 5; ERSOW
// paper eq. 3 and its conclusion): the geometric model (vision/omni_ground_model.hpp)
// against floor points projected through the sim-ersow board's unified-model camera and the
// sim-sanbot board's traced cone mirror; and the fitted forms
// (vision/radial_distance_fit.hpp) on radii measured in rendered frames: the centre of a
// white floor line found along the image ray, at known distances 0.5 to 4.3 m (ERSOW) and
// 1.5 to 4.5 m (SanBot), with the frame's sensor noise. Each fit's held-out error is
// compared, and the chosen fit is checked against the true distance of floor points it was
// not fitted to.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <unistd.h>
#include <sys/wait.h>

#include "heap_counter.hpp"
#include "qr_frames.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/omni_camera.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/mocks/scene_renderer.hpp"
#include "touchline/vision/omni_ground_model.hpp"
#include "touchline/vision/radial_distance_fit.hpp"

namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
namespace field = touchline::field;
namespace vision = touchline::vision;
namespace test = touchline::test;

namespace {

using OmniCamera = touchline::boards::OmniCameraModel;

// The omni camera of a board file, as its sim camera device renders through it.
OmniCamera board_omni_camera(const char* board_file) {
  return touchline::boards::omni_camera_model(touchline::boards::load_board(board_file));
}

const OmniCamera& ersow() {
  static const OmniCamera c = board_omni_camera(TOUCHLINE_SOURCE_DIR "/boards/sim-ersow.toml");
  return c;
}
const OmniCamera& sanbot() {
  static const OmniCamera c = board_omni_camera(TOUCHLINE_SOURCE_DIR "/boards/sim-sanbot.toml");
  return c;
}

// A floor point `d` metres away at image azimuth `az` in the camera frame (z down to the floor).
hal::Vec3 floor_point(const OmniCamera& cam, double d, double az) {
  return {d * std::cos(az), d * std::sin(az), cam.viewpoint_height_m};
}

double radius_of(const OmniCamera& cam, const hal::Pixel& p) {
  return std::hypot(p[0] - cam.intrinsics.cx, p[1] - cam.intrinsics.cy);
}

// ---------------------------------------------------------------------------------------
// The geometric model.

// Floor points from `near` to `far`, all around: the model's distance at the pixel where
// each projects is its true distance, its inverse gives back the pixel's radius, and the
// floor point of the pixel is the point. Returns the worst relative distance error.
double check_against_projection(const OmniCamera& cam, const vision::OmniGroundModel& model, double near, double far,
                                double radius_tolerance_px) {
  double worst = 0.0;
  int checked = 0;
  for (double d = near; d <= far; d *= 1.05) {
    for (double az = -3.0; az < 3.2; az += 0.7) {
      const hal::Vec3 p = floor_point(cam, d, az);
      const auto px = hal::project(cam.intrinsics, p);
      if (!px) continue;
      ++checked;
      const double r = radius_of(cam, *px);
      const auto dm = model.distance_m(r);
      EXPECT_TRUE(dm.has_value()) << "d " << d << " m at r " << r << " px";
      if (!dm) continue;
      worst = std::max(worst, std::abs(*dm - d) / d);
      const auto rm = model.radius_px(d);
      EXPECT_TRUE(rm.has_value()) << "d " << d;
      if (rm) {
        EXPECT_NEAR(*rm, r, radius_tolerance_px) << "d " << d << " m";
      }
      const auto fp = model.floor_point(*px);
      EXPECT_TRUE(fp.has_value());
      if (fp) {
        EXPECT_LT(std::hypot((*fp)[0] - p[0], (*fp)[1] - p[1]), 1e-4 * d) << "d " << d;
      }
    }
  }
  EXPECT_GT(checked, 100);
  std::printf("  %d floor points, worst relative distance error %.2g\n", checked, worst);
  return worst;
}

TEST(OmniGroundModel, ErsowFloorPointsAreAtTheirDistance) {
  // The unified model (xi 0.9), 0.6 m up: from 0.2 m (near the inner edge) to 30 m.
  // Measured: at most 4e-6 relative.
  const vision::OmniGroundModel model(ersow().intrinsics, ersow().viewpoint_height_m);
  EXPECT_NEAR(model.min_distance_m(), 0.6 * std::tan(std::atan2(40.0, 288.0) * 2.0), 0.05);  // about 0.17 m
  EXPECT_LT(check_against_projection(ersow(), model, 0.2, 30.0, 2e-3), 1e-5);
  // The board's rim is where the horizon is (gamma = xi * rim): every ring pixel meets the
  // floor, and the rim itself does not answer.
  EXPECT_NEAR(model.floor_limit_radius_px(), ersow().intrinsics.outer_radius_px, 1e-6);
  EXPECT_GT(model.distance_m(ersow().intrinsics.outer_radius_px - 0.5).value(), 30.0);
  EXPECT_FALSE(model.distance_m(ersow().intrinsics.outer_radius_px).has_value());
  EXPECT_FALSE(model.distance_m(ersow().intrinsics.inner_radius_px - 0.1).has_value());  // the robot's own reflection
  EXPECT_FALSE(model.distance_m(std::nan("")).has_value());
  EXPECT_FALSE(model.radius_px(0.1).has_value());  // nearer than the ring sees
  EXPECT_FALSE(model.radius_px(std::numeric_limits<double>::infinity()).has_value());
  EXPECT_FALSE(model.radius_px(-1.0).has_value());
}

TEST(OmniGroundModel, AHorizonInsideTheRingIsReportedAndNothingPastItAnswers) {
  // The same mirror with a shorter focal length: the horizon at gamma / xi = 256 px, inside
  // the 320 px ring; past it the rays look up.
  OmniCamera cam = ersow();
  cam.intrinsics.gamma = 0.8 * cam.intrinsics.outer_radius_px * cam.intrinsics.xi;
  const vision::OmniGroundModel model(cam.intrinsics, cam.viewpoint_height_m);
  EXPECT_TRUE(model.horizon_in_ring());
  EXPECT_NEAR(model.floor_limit_radius_px(), cam.intrinsics.gamma / cam.intrinsics.xi, 1e-6);
  for (double r = 40.0; r < 320.0; r += 0.37) {
    const auto d = model.distance_m(r);
    if (r < 256.0 - 1e-6) {
      ASSERT_TRUE(d.has_value()) << r;
      EXPECT_TRUE(std::isfinite(*d) && *d > 0.0) << r;
    } else {
      EXPECT_FALSE(d.has_value()) << r << " px is past the horizon, yet d = " << *d;
    }
  }
  EXPECT_LT(model.radius_px(1e9).value(), 256.0);  // a very far point is just inside the horizon
  EXPECT_LT(check_against_projection(cam, model, 0.3, 30.0, 2e-3), 1e-5);
}

TEST(OmniGroundModel, SanbotConeMirrorFloorPointsAreAtTheirDistance) {
  // The traced cone (no single viewpoint; the model puts the rays on the axis, as the
  // renderer does), 0.35 m up. The tip masks the near floor: the ring sees it from about
  // 2 m. Measured: at most 3e-8 relative.
  const vision::OmniGroundModel model(sanbot().intrinsics, sanbot().viewpoint_height_m);
  EXPECT_GT(model.min_distance_m(), 1.8);
  EXPECT_LT(model.min_distance_m(), 2.2);
  EXPECT_LT(check_against_projection(sanbot(), model, model.min_distance_m() * 1.001, 40.0, 2e-3), 1e-5);
}

TEST(OmniGroundModel, TheBoardsCameraIsTheRenderersCamera) {
  // sim-ersow's omni camera: xi 0.9 from the file, the rim at half the 640 px image and at
  // the horizon (gamma = xi * rim), 0.6 m up.
  EXPECT_DOUBLE_EQ(ersow().intrinsics.xi, 0.9);
  EXPECT_DOUBLE_EQ(ersow().intrinsics.outer_radius_px, 320.0);
  EXPECT_DOUBLE_EQ(ersow().intrinsics.gamma, 288.0);
  EXPECT_DOUBLE_EQ(ersow().viewpoint_height_m, 0.6);
  EXPECT_EQ(sanbot().intrinsics.kind, hal::MirrorKind::traced);
  EXPECT_DOUBLE_EQ(sanbot().viewpoint_height_m, 0.35);
  const auto avbsls = touchline::boards::load_board(TOUCHLINE_SOURCE_DIR "/boards/sim-avbsls.toml");
  try {
    (void)touchline::boards::omni_camera_model(avbsls);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sim-avbsls.toml: no device 'omni_camera'"), std::string::npos) << e.what();
  }
  try {
    (void)touchline::boards::omni_camera_model(avbsls, "head_camera");
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("is no omnidirectional camera"), std::string::npos) << e.what();
  }
}

TEST(OmniGroundModel, BadInputIsRefused) {
  EXPECT_THROW(vision::OmniGroundModel(ersow().intrinsics, 0.0), std::invalid_argument);
  EXPECT_THROW(vision::OmniGroundModel(ersow().intrinsics, std::nan("")), std::invalid_argument);
  EXPECT_THROW(vision::OmniGroundModel(ersow().intrinsics, 0.6, 0.0), std::invalid_argument);
  hal::OmniIntrinsics empty = ersow().intrinsics;
  empty.outer_radius_px = empty.inner_radius_px;
  EXPECT_THROW(vision::OmniGroundModel(empty, 0.6), std::invalid_argument);
  hal::OmniIntrinsics up = ersow().intrinsics;  // the inner edge past the horizon: no floor
  up.gamma = 30.0;
  try {
    vision::OmniGroundModel(up, 0.6);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("horizon"), std::string::npos) << e.what();
  }
}

TEST(OmniGroundModel, LookupsDoNotAllocate) {
  const vision::OmniGroundModel model(ersow().intrinsics, ersow().viewpoint_height_m);
  double sum = 0.0;
  const auto before = touchline::testing::heap_allocations();
  for (double r = 0.0; r < 330.0; r += 0.5) {
    sum += model.distance_m(r).value_or(0.0) + model.radius_px(r / 50.0).value_or(0.0);
    sum += model.floor_point({ersow().intrinsics.cx + r, ersow().intrinsics.cy}).value_or(std::array<double, 2>{})[0];
  }
  EXPECT_EQ(touchline::testing::heap_allocations(), before);
  EXPECT_GT(sum, 0.0);
}

// ---------------------------------------------------------------------------------------
// Radii measured in rendered frames.

// The luma of a YUYV frame at a sub-pixel position (bilinear).
double luma(const test::YuyvFrame& f, double u, double v) {
  const int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
  if (u0 < 0 || v0 < 0 || u0 + 1 >= f.width || v0 + 1 >= f.height) return 0.0;
  auto y = [&](int uu, int vv) { return std::to_integer<int>(f.bytes[(static_cast<std::size_t>(vv) * f.width + uu) * 2]); };
  const double a = u - u0, b = v - v0;
  return (1 - b) * ((1 - a) * y(u0, v0) + a * y(u0 + 1, v0)) + b * ((1 - a) * y(u0, v0 + 1) + a * y(u0 + 1, v0 + 1));
}

// The radius of the first bright line along the image ray from the centre in direction
// `dir`: the middle of where the luma crosses `threshold` going up and coming down.
std::optional<double> line_radius(const test::YuyvFrame& f, const hal::OmniIntrinsics& k, std::array<double, 2> dir,
                                  double threshold) {
  constexpr double kStep = 0.1;
  std::optional<double> rise;
  double prev_r = k.inner_radius_px + 2.0;
  double prev = luma(f, k.cx + prev_r * dir[0], k.cy + prev_r * dir[1]);
  for (double r = prev_r + kStep; r < k.outer_radius_px - 2.0; r += kStep) {
    const double y = luma(f, k.cx + r * dir[0], k.cy + r * dir[1]);
    const double cross = prev_r + kStep * (threshold - prev) / (y - prev);
    if (!rise && prev < threshold && y >= threshold) rise = cross;
    if (rise && prev >= threshold && y < threshold) return 0.5 * (*rise + cross);
    prev = y;
    prev_r = r;
  }
  return std::nullopt;
}

double luma_of(field::Rgb c) { return 16 + 0.257 * c.r + 0.504 * c.g + 0.098 * c.b; }

// A robot `d` metres in front of a floor line (the line across its heading), the frame of
// its omni camera, and the measured radius of the line's centre at image bearings `phis`
// (from the heading; the line's centre there is d / cos(phi) away).
void measure(const OmniCamera& cam, const field::Field& f, const hal::Pose2& robot, double d,
             std::span<const double> phis, std::uint64_t seed, std::vector<vision::RadialSample>& out) {
  mocks::SceneRenderer renderer(f, cam.intrinsics);
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(cam.intrinsics.width) * cam.intrinsics.height * 3);
  mocks::SceneBall no_ball;
  no_ball.visible = false;
  const auto pose = mocks::omni_camera_pose(robot, {0.0, cam.viewpoint_height_m});
  renderer.render(pose, no_ball, rgb);
  const auto frame = test::to_yuyv(rgb, cam.intrinsics.width, cam.intrinsics.height, 2.0, seed);
  const double threshold = 0.5 * (luma_of(f.carpet) + luma_of(field::named_color("white").value()));
  for (const double phi : phis) {
    const double dist = d / std::cos(phi);
    const double bearing = robot.theta_rad + phi;
    const hal::Vec3 world{robot.x_m + dist * std::cos(bearing), robot.y_m + dist * std::sin(bearing), 0.0};
    // The ray's direction in the image (where the bearing points), from the camera's pose.
    const auto px = hal::project(cam.intrinsics, mocks::to_camera_frame(pose, world));
    ASSERT_TRUE(px.has_value()) << "the line at " << dist << " m is not in the ring";
    const double rt = radius_of(cam, *px);
    const auto r = line_radius(frame, cam.intrinsics, {((*px)[0] - cam.intrinsics.cx) / rt, ((*px)[1] - cam.intrinsics.cy) / rt}, threshold);
    ASSERT_TRUE(r.has_value()) << "no line found at " << dist << " m";
    EXPECT_NEAR(*r, rt, 1.5) << "the measured line centre at " << dist << " m";
    out.push_back({*r, dist});
  }
}

const field::Field& ersow_field() {
  static const field::Field f = [] {
    field::Field g = touchline::boards::load_field(TOUCHLINE_SOURCE_DIR "/boards/fields/msl-ersow.toml");
    g.goals.clear();  // MSL goals are white: not a floor line
    return g;
  }();
  return f;
}

// The ERSOW robot at (-d, 4) facing the halfway line (x = 0), d from 0.5 to 4 m, the line
// measured at bearings -20 to 20 degrees (away from the centre circle and the touch line).
const std::vector<vision::RadialSample>& ersow_samples() {
  static const std::vector<vision::RadialSample> s = [] {
    std::vector<vision::RadialSample> out;
    const std::vector<double> phis = {hal::deg_to_rad(-20.0), hal::deg_to_rad(-10.0), 0.0, hal::deg_to_rad(10.0),
                                      hal::deg_to_rad(20.0)};
    std::uint64_t seed = 0;
    for (double d = 0.5; d <= 4.0 + 1e-9; d += 0.25) {
      measure(ersow(), ersow_field(), {-d, 4.0, 0.0}, d, phis, ++seed, out);
    }
    return out;
  }();
  return s;
}

// The true distance error of a fitted curve at floor points it was not fitted to
// (projected at 0.55 to 4.2 m, between the samples).
double true_rmse(const OmniCamera& cam, const vision::RadialCurve& c, double near, double far) {
  double sum = 0.0;
  int n = 0;
  for (double d = near; d <= far; d += 0.0731) {
    const auto px = hal::project(cam.intrinsics, floor_point(cam, d, 0.3));
    const auto dm = c.distance_m(radius_of(cam, px.value()));
    if (!dm) {
      ADD_FAILURE() << vision::radial_form_name(c.form) << " has no distance at " << d << " m";
      continue;
    }
    sum += (*dm - d) * (*dm - d);
    ++n;
  }
  return std::sqrt(sum / std::max(n, 1));
}

void print(const vision::RadialDistanceFit& fit) {
  for (const auto& c : fit.curves()) {
    std::printf("  %-20s held-out RMSE %.4f m, max %.4f m, fit RMSE %.4f m: %s\n",
                std::string(vision::radial_form_name(c.form)).c_str(), c.heldout_rmse_m, c.heldout_max_m,
                c.fit_rmse_m, c.describe().c_str());
  }
  for (const auto& s : fit.skipped()) std::printf("  skipped %s\n", s.c_str());
  std::printf("  best: %s\n", std::string(vision::radial_form_name(fit.best().form)).c_str());
}

TEST(RadialDistanceFit, ErsowMeasuredLineRadiiBeatTheStraightLine) {
  const auto& s = ersow_samples();
  ASSERT_EQ(s.size(), 15u * 5u);
  // Without the mirror's model, as a team with an unknown mirror: linear, polynomial,
  // exponential. Measured held out: linear 0.46 m, exponential 0.063 m, the polynomial
  // (degree 5) 0.014 m; at unseen points the polynomial is 0.009 m off, the line 0.39 m.
  const auto fit = vision::RadialDistanceFit::fit(s);
  std::printf("ERSOW, empirical forms (%zu samples):\n", s.size());
  print(fit);
  const auto* linear = fit.curve(vision::RadialForm::linear);
  ASSERT_NE(linear, nullptr);
  ASSERT_NE(fit.curve(vision::RadialForm::polynomial), nullptr);
  ASSERT_NE(fit.curve(vision::RadialForm::exponential), nullptr);
  EXPECT_NE(fit.best().form, vision::RadialForm::linear);
  EXPECT_GT(linear->heldout_rmse_m, 0.10);  // the straight line through a tan-like curve
  EXPECT_LT(fit.best().heldout_rmse_m, 0.03);
  EXPECT_GT(linear->heldout_rmse_m, 5.0 * fit.best().heldout_rmse_m);
  // At floor points it never saw, the chosen curve is as good as its held-out error said.
  const double best_true = true_rmse(ersow(), fit.best(), 0.55, 4.2);
  const double linear_true = true_rmse(ersow(), *linear, 0.55, 4.2);
  std::printf("  true RMSE at unseen points: best %.4f m, linear %.4f m\n", best_true, linear_true);
  EXPECT_LT(best_true, 0.03);
  EXPECT_GT(linear_true, 5.0 * best_true);
}

TEST(RadialDistanceFit, OnThePapersRangeTheLineIsCloserButStillWorse) {
  // The paper's Table II spans 0.4 to 2.6 m; over the samples up to 2.6 m the line does
  // better than over 4.3 m, and still far worse than the curves. Measured held out: linear
  // 0.19 m, exponential 0.022 m, polynomial (degree 4) 0.006 m.
  std::vector<vision::RadialSample> s;
  for (const auto& x : ersow_samples()) {
    if (x.distance_m <= 2.6) s.push_back(x);
  }
  const auto fit = vision::RadialDistanceFit::fit(s);
  std::printf("ERSOW up to 2.6 m (%zu samples):\n", s.size());
  print(fit);
  const auto* linear = fit.curve(vision::RadialForm::linear);
  ASSERT_NE(linear, nullptr);
  EXPECT_LT(linear->heldout_rmse_m, 0.3);  // over 4.3 m: 0.46 m
  EXPECT_GT(linear->heldout_rmse_m, 10.0 * fit.best().heldout_rmse_m);
}

TEST(RadialDistanceFit, ErsowModelFitRecoversTheHeight) {
  // With the nominal mirror model but a wrong height (0.5 m; the board's is 0.6 m): the
  // model forms fit h, and the scale stays at 1. Measured: h 0.5999 m, 0.009 m held out;
  // with the scale h 0.6013 m, s 0.9995.
  const auto nominal = std::make_shared<const vision::OmniGroundModel>(ersow().intrinsics, 0.5);
  const auto fit = vision::RadialDistanceFit::fit(ersow_samples(), {}, nominal);
  std::printf("ERSOW, with the nominal mirror:\n");
  print(fit);
  const auto* h = fit.curve(vision::RadialForm::model_height);
  const auto* hs = fit.curve(vision::RadialForm::model_height_scale);
  ASSERT_NE(h, nullptr);
  ASSERT_NE(hs, nullptr);
  EXPECT_NEAR(h->c[0], ersow().viewpoint_height_m, 0.005);
  EXPECT_NEAR(hs->c[0], ersow().viewpoint_height_m, 0.01);
  EXPECT_NEAR(hs->c[1], 1.0, 0.005);
  EXPECT_LT(fit.best().heldout_rmse_m, 0.03);
  EXPECT_GT(fit.curve(vision::RadialForm::linear)->heldout_rmse_m, 5.0 * fit.best().heldout_rmse_m);
  EXPECT_LT(true_rmse(ersow(), *h, 0.55, 4.2), 0.02);
  // The model form extrapolates where the samples did not reach; the empirical ones refuse.
  const double far_r = radius_of(ersow(), hal::project(ersow().intrinsics, floor_point(ersow(), 6.0, 0.0)).value());
  EXPECT_NEAR(h->distance_m(far_r).value(), 6.0, 0.1);
  EXPECT_FALSE(fit.curve(vision::RadialForm::linear)->distance_m(far_r).has_value());
}

TEST(RadialDistanceFit, AMisScaledImageNeedsTheScale) {
  // The nominal mirror's focal length is 6% off what the camera has (a different crop or
  // lens): the height alone cannot absorb it, the height and a scale can. Measured held
  // out: model_height 0.16 m, model_height_scale 0.007 m with s = 0.9427 (1 / 1.06 = 0.9434).
  hal::OmniIntrinsics wrong = ersow().intrinsics;
  wrong.gamma *= 1.0 / 1.06;
  wrong.outer_radius_px *= 1.0 / 1.06;  // the same mirror, its image smaller
  wrong.inner_radius_px *= 1.0 / 1.06;
  const auto nominal = std::make_shared<const vision::OmniGroundModel>(wrong, 0.6);
  // Samples within the nominal's floor ring once scaled: up to 3.5 m.
  std::vector<vision::RadialSample> s;
  for (const auto& x : ersow_samples()) {
    if (x.distance_m <= 3.5) s.push_back(x);
  }
  const auto fit = vision::RadialDistanceFit::fit(s, {}, nominal);
  std::printf("ERSOW, nominal image 6%% small:\n");
  print(fit);
  const auto* h = fit.curve(vision::RadialForm::model_height);
  const auto* hs = fit.curve(vision::RadialForm::model_height_scale);
  ASSERT_NE(hs, nullptr);
  EXPECT_NEAR(hs->c[1], 1.0 / 1.06, 0.005);
  EXPECT_NEAR(hs->c[0], 0.6, 0.01);
  EXPECT_LT(hs->heldout_rmse_m, 0.03);
  if (h) {
    EXPECT_GT(h->heldout_rmse_m, 2.0 * hs->heldout_rmse_m);
  }
}

// The SanBot home has no floor lines; a room with a 5 cm white tape across the floor.
field::Field taped_room() {
  field::Field f;
  f.length_m = 14.0;
  f.width_m = 14.0;
  f.carpet = {200, 180, 150};  // beige, as the SanBot home's floor
  f.lines.push_back({{0.0, -6.0}, {0.0, 6.0}, 0.05});
  return f;
}

TEST(RadialDistanceFit, SanbotConeMirror) {
  // The cone sees the floor from about 2 m; the tape from 2.1 to 5.1 m ahead, at bearings
  // -30 to 30 degrees (up to 5.9 m). At 4 m a pixel is about 3 cm of floor. Measured held
  // out: linear 0.29 m, exponential 0.027 m, polynomial (degree 5) 0.009 m, model_height
  // (from a nominal 0.3 m) 0.009 m with h = 0.3501 m.
  const field::Field f = taped_room();
  std::vector<vision::RadialSample> s;
  const std::vector<double> phis = {hal::deg_to_rad(-30.0), hal::deg_to_rad(-15.0), 0.0, hal::deg_to_rad(15.0),
                                    hal::deg_to_rad(30.0)};
  std::uint64_t seed = 100;
  for (double d = 2.1; d <= 5.1 + 1e-9; d += 0.25) measure(sanbot(), f, {-d, 0.0, 0.0}, d, phis, ++seed, s);
  const auto nominal = std::make_shared<const vision::OmniGroundModel>(sanbot().intrinsics, 0.3);
  const auto fit = vision::RadialDistanceFit::fit(s, {}, nominal);
  std::printf("SanBot cone (%zu samples):\n", s.size());
  print(fit);
  const auto* linear = fit.curve(vision::RadialForm::linear);
  ASSERT_NE(linear, nullptr);
  EXPECT_NE(fit.best().form, vision::RadialForm::linear);
  EXPECT_GT(linear->heldout_rmse_m, 3.0 * fit.best().heldout_rmse_m);
  EXPECT_LT(fit.best().heldout_rmse_m, 0.03);
  EXPECT_NEAR(fit.curve(vision::RadialForm::model_height)->c[0], sanbot().viewpoint_height_m, 0.005);
  // Without the mirror the polynomial is the best of the empirical forms, near the model.
  const auto* poly = fit.curve(vision::RadialForm::polynomial);
  ASSERT_NE(poly, nullptr);
  EXPECT_LT(poly->heldout_rmse_m, 0.03);
  EXPECT_GT(linear->heldout_rmse_m, 5.0 * poly->heldout_rmse_m);
  EXPECT_LT(true_rmse(sanbot(), fit.best(), 2.2, 5.8), 0.03);
}

// ---------------------------------------------------------------------------------------
// Bad input.

std::string thrown(const std::vector<vision::RadialSample>& s) {
  try {
    (void)vision::RadialDistanceFit::fit(s);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(RadialDistanceFit, BadSamplesAreRefusedWithTheSample) {
  const std::vector<vision::RadialSample> good = {{100, 0.5}, {150, 1.0}, {200, 2.0}, {230, 3.0}, {250, 4.0}};
  EXPECT_EQ(thrown(good), "");
  EXPECT_NE(thrown({{100, 0.5}, {150, 1.0}, {200, 2.0}}).find("at least 4"), std::string::npos);
  auto nan = good;
  nan[2].distance_m = std::nan("");
  EXPECT_NE(thrown(nan).find("sample 3"), std::string::npos) << thrown(nan);
  auto negative = good;
  negative[1].radius_px = -5;
  EXPECT_NE(thrown(negative).find("sample 2"), std::string::npos) << thrown(negative);
  auto back = good;
  back[3].distance_m = 1.5;  // nearer than the sample at a smaller radius
  EXPECT_NE(thrown(back).find("not monotone"), std::string::npos) << thrown(back);
  EXPECT_NE(thrown(back).find("sample 4"), std::string::npos) << thrown(back);
  auto inside = good;  // the farthest seen at the nearest's radius
  inside[4].radius_px = 100;
  EXPECT_NE(thrown(inside).find("not monotone"), std::string::npos) << thrown(inside);
  // Within the noise allowed (2 px): a farther sample a pixel nearer the centre, and two
  // bearings of one station at different radii, are data, not errors.
  auto noisy = good;
  noisy[2].radius_px = 149.0;
  noisy.push_back({203.0, 2.0});
  EXPECT_EQ(thrown(noisy), "");
  EXPECT_NE(thrown({{100, 0.5}, {110, 0.5}, {150, 1.0}, {200, 2.0}, {220, 2.0}}).find("3 distinct distances"),
            std::string::npos);
  // Few samples: the forms that need more are skipped, with the reason.
  const auto fit = vision::RadialDistanceFit::fit(std::vector<vision::RadialSample>(good.begin(), good.begin() + 4));
  EXPECT_NE(fit.curve(vision::RadialForm::linear), nullptr);
  EXPECT_EQ(fit.curve(vision::RadialForm::exponential), nullptr);
  ASSERT_FALSE(fit.skipped().empty());
  EXPECT_NE(fit.skipped()[0].find("needs"), std::string::npos) << fit.skipped()[0];
}

TEST(RadialDistanceFit, ExactFormsAreRecovered) {
  // Samples of an exact exponential and an exact line: each form fits its own with no
  // held-out error, and is chosen.
  std::vector<vision::RadialSample> e, l;
  for (double r = 60; r <= 280; r += 20) {
    e.push_back({r, 0.2 * std::exp(0.012 * r) + 0.1});
    l.push_back({r, 0.01 * r - 0.3});
  }
  const auto fe = vision::RadialDistanceFit::fit(e);
  EXPECT_LT(fe.curve(vision::RadialForm::exponential)->heldout_rmse_m, 1e-6);
  EXPECT_NEAR(fe.curve(vision::RadialForm::exponential)->distance_m(170).value(), 0.2 * std::exp(0.012 * 170) + 0.1,
              1e-6);
  EXPECT_GT(fe.curve(vision::RadialForm::linear)->heldout_rmse_m, 0.05);
  const auto fl = vision::RadialDistanceFit::fit(l);
  EXPECT_EQ(fl.best().form, vision::RadialForm::linear);
  EXPECT_NEAR(fl.best().distance_m(123).value(), 0.93, 1e-9);
  EXPECT_FALSE(fl.best().distance_m(290).has_value());  // past the samples
  const auto before = touchline::testing::heap_allocations();
  double sum = 0;
  for (const auto& c : fe.curves()) sum += c.distance_m(150).value_or(0);
  EXPECT_EQ(touchline::testing::heap_allocations(), before);
  EXPECT_GT(sum, 0);
}

TEST(RadialDistanceFit, TheHeldOutErrorLeavesOutEachDistanceWhole) {
  // Two bearings per distance (radii 0.4 px apart), the distances on the ERSOW mirror's
  // curve: the linear form's held-out RMSE is that of lines fitted by hand without each
  // distance's pair, and it exceeds the in-sample RMSE.
  const vision::OmniGroundModel mirror(ersow().intrinsics, ersow().viewpoint_height_m);
  std::vector<vision::RadialSample> s;
  for (double d = 0.5; d <= 3.0; d += 0.5) {
    const double r = mirror.radius_px(d).value();
    s.push_back({r - 0.2, d});
    s.push_back({r + 0.2, d});
  }
  double sum = 0.0;
  for (std::size_t out = 0; out < s.size(); out += 2) {
    double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (i == out || i == out + 1) continue;
      n += 1, sx += s[i].radius_px, sy += s[i].distance_m;
      sxx += s[i].radius_px * s[i].radius_px, sxy += s[i].radius_px * s[i].distance_m;
    }
    const double b = (n * sxy - sx * sy) / (n * sxx - sx * sx), a = (sy - b * sx) / n;
    for (std::size_t i = out; i < out + 2; ++i) sum += std::pow(a + b * s[i].radius_px - s[i].distance_m, 2);
  }
  const auto fit = vision::RadialDistanceFit::fit(s);
  const auto* linear = fit.curve(vision::RadialForm::linear);
  ASSERT_NE(linear, nullptr);
  EXPECT_NEAR(linear->heldout_rmse_m, std::sqrt(sum / static_cast<double>(s.size())), 1e-9);
  EXPECT_GT(linear->heldout_rmse_m, linear->fit_rmse_m);
  // Six distances: the polynomial is tried up to degree 3 (a fold's five distances must
  // over-determine it), and the exponential (three parameters, five distances) is fitted.
  EXPECT_NE(fit.curve(vision::RadialForm::exponential), nullptr);
  ASSERT_NE(fit.curve(vision::RadialForm::polynomial), nullptr);
  EXPECT_LE(fit.curve(vision::RadialForm::polynomial)->degree, 3);
  bool skipped_degree_4 = false;
  for (const auto& why : fit.skipped()) skipped_degree_4 = skipped_degree_4 || why.find("polynomial degree 4: 6 distances") == 0;
  EXPECT_TRUE(skipped_degree_4);
}

TEST(RadialDistanceFit, ReadsSamplesFromCsv) {
  const auto dir = std::filesystem::temp_directory_path() / "omni_range_test";
  std::filesystem::create_directories(dir);
  const auto good = dir / "good.csv";
  std::ofstream(good) << "# ERSOW, measured\nradius_px,distance_m\n110.5, 0.5\n\n160,1.0  # tape\n";
  const auto s = vision::read_radial_samples(good);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_DOUBLE_EQ(s[0].radius_px, 110.5);
  EXPECT_DOUBLE_EQ(s[1].distance_m, 1.0);
  auto error = [&](const std::string& text) {
    const auto p = dir / "bad.csv";
    std::ofstream(p) << text;
    try {
      (void)vision::read_radial_samples(p);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error("radius,distance\n").find(":1: expected the header"), std::string::npos);
  EXPECT_NE(error("radius_px,distance_m\n100,x\n").find(":2: expected a positive number, found 'x'"), std::string::npos);
  EXPECT_NE(error("radius_px,distance_m\n100\n").find(":2: expected 2 cells"), std::string::npos);
  EXPECT_NE(error("radius_px,distance_m\n100,nan\n").find(":2:"), std::string::npos);
  EXPECT_NE(error("").find("empty"), std::string::npos);
  EXPECT_THROW(vision::read_radial_samples(dir / "missing.csv"), std::runtime_error);
  std::filesystem::remove_all(dir);
}

// `touchline calibrate omni` on the ERSOW samples measured above, with the board's mirror
// as the nominal model: every form's held-out RMSE printed, the library's choice written.
TEST(CalibrateOmniCommand, FitsTheSamplesAndWritesTheChoice) {
  const auto dir = std::filesystem::temp_directory_path() / ("touchline-omni-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    std::ofstream csv(dir / "samples.csv");
    csv.precision(10);
    csv << "radius_px,distance_m\n# the halfway line from the ERSOW robot, rendered\n";
    for (const auto& x : ersow_samples()) csv << x.radius_px << ',' << x.distance_m << '\n';
  }
  auto run = [&](const std::string& args) {
    const std::string cmd = std::string(TOUCHLINE_BINARY) + " calibrate omni " + args + " > " + (dir / "log").string() +
                            " 2>&1";
    const int status = std::system(cmd.c_str());
    std::stringstream log;
    log << std::ifstream(dir / "log").rdbuf();
    return std::pair{WEXITSTATUS(status), log.str()};
  };
  const auto [code, log] = run("--samples " + (dir / "samples.csv").string() + " --board " TOUCHLINE_SOURCE_DIR
                               "/boards/sim-ersow.toml --out " + (dir / "omni.toml").string());
  ASSERT_EQ(code, 0) << log;
  for (const char* form : {"linear ", "polynomial ", "exponential ", "model_height ", "model_height_scale "}) {
    EXPECT_NE(log.find(std::string("  ") + form), std::string::npos) << form << " missing in\n" << log;
  }
  const auto library = vision::RadialDistanceFit::fit(
      ersow_samples(), {}, std::make_shared<const vision::OmniGroundModel>(ersow().intrinsics, ersow().viewpoint_height_m));
  EXPECT_NE(log.find(std::string("best: ") + std::string(vision::radial_form_name(library.best().form))),
            std::string::npos)
      << log;
  std::stringstream toml;
  toml << std::ifstream(dir / "omni.toml").rdbuf();
  EXPECT_NE(toml.str().find("form = \"" + std::string(vision::radial_form_name(library.best().form)) + "\""),
            std::string::npos)
      << toml.str();
  const auto at = toml.str().find("\nheldout_rmse_m = ");
  ASSERT_NE(at, std::string::npos) << toml.str();
  EXPECT_NEAR(std::stod(toml.str().substr(at + 18)), library.best().heldout_rmse_m, 1e-6);

  std::ofstream(dir / "bad.csv") << "radius_px,distance_m\n100,0.5\n150,far\n";
  const auto [bad_code, bad_log] = run("--samples " + (dir / "bad.csv").string());
  EXPECT_EQ(bad_code, 1);
  EXPECT_NE(bad_log.find("bad.csv:3: expected a positive number, found 'far'"), std::string::npos) << bad_log;
  std::ofstream(dir / "back.csv") << "radius_px,distance_m\n100,0.5\n150,1\n140,2\n200,3\n220,4\n";
  const auto [back_code, back_log] = run("--samples " + (dir / "back.csv").string());
  EXPECT_EQ(back_code, 1);
  EXPECT_NE(back_log.find("not monotone"), std::string::npos) << back_log;
  const auto [board_code, board_log] =
      run("--samples " + (dir / "samples.csv").string() + " --board " TOUCHLINE_SOURCE_DIR "/boards/sim-avbsls.toml");
  EXPECT_EQ(board_code, 2);
  EXPECT_NE(board_log.find("no device 'omni_camera'"), std::string::npos) << board_log;
  std::filesystem::remove_all(dir);
}

// The fits' TOML read back (what a board's ERSOW method loads): every form gives the
// distances its fitted curve gives, "best" is the chosen one, and a missing form, a model form
// without its mirror or a broken file is refused with the file and line.
TEST(RadialDistanceFit, TheTomlReadsBackEveryForm) {
  const auto nominal = std::make_shared<const vision::OmniGroundModel>(ersow().intrinsics, ersow().viewpoint_height_m);
  const auto fit = vision::RadialDistanceFit::fit(ersow_samples(), {}, nominal);
  const auto dir = std::filesystem::temp_directory_path() / ("touchline-omni-toml-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto file = dir / "omni.toml";
  std::ofstream(file) << vision::radial_fit_toml(fit, "a test");
  for (const auto& c : fit.curves()) {
    const auto read = vision::read_radial_curve(file, vision::radial_form_name(c.form), nominal);
    EXPECT_EQ(read.form, c.form);
    EXPECT_NEAR(read.heldout_rmse_m, c.heldout_rmse_m, 1e-9);
    for (double r = c.min_radius_px; r <= c.max_radius_px; r += 7.3) {
      const auto want = c.distance_m(r), got = read.distance_m(r);
      ASSERT_EQ(want.has_value(), got.has_value()) << vision::radial_form_name(c.form) << " at " << r;
      if (want) {
        EXPECT_NEAR(*got, *want, 1e-7 * std::max(1.0, *want)) << vision::radial_form_name(c.form) << " at " << r;
      }
    }
  }
  EXPECT_EQ(vision::read_radial_curve(file, "best", nominal).form, fit.best().form);
  const auto message = [&](const std::filesystem::path& f, std::string_view form,
                           std::shared_ptr<const vision::OmniGroundModel> m) -> std::string {
    try {
      (void)vision::read_radial_curve(f, form, std::move(m));
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(message(file, "cubic", nominal).find("'cubic' is no fit's form"), std::string::npos);
  EXPECT_NE(message(file, "model_height", nullptr).find("needs the nominal mirror"), std::string::npos);
  std::ofstream(dir / "old.toml") << "[omni_range]\nform = \"linear\"\n";
  EXPECT_NE(message(dir / "old.toml", "best", nullptr).find("old.toml:1: no [omni_range.linear] table"), std::string::npos)
      << message(dir / "old.toml", "best", nullptr);
  std::ofstream(dir / "bad.toml") << "[omni_range.linear]\ndegree = 1\nx_mid_px = 1\nx_half_px = 1\n"
                                     "min_radius_px = 0\nmax_radius_px = 9\nheldout_rmse_m = 0\ncoefficients = [1]\n";
  EXPECT_NE(message(dir / "bad.toml", "linear", nullptr).find("bad.toml:8: [omni_range.linear] coefficients: expected an array of 2"),
            std::string::npos)
      << message(dir / "bad.toml", "linear", nullptr);
  std::ofstream(dir / "broken.toml") << "[omni_range\n";
  EXPECT_NE(message(dir / "broken.toml", "best", nullptr).find("broken.toml:1: not valid TOML"), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
