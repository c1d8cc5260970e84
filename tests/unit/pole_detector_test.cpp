// The landmark pole detector (AVBSLS 3.2) on frames the simulator renders of the AVBSLS
// field (boards/fields/robocup-kidsize-2009.toml) through the sim-avbsls camera (320x240,
// 60 degree view, 0.45 m up), at near-mode distances (0.5 to 1.9 m) and several bearings
// and tilts, against the truth worked out from the pole's cylinder: its silhouette's sides
// are the vertical lines through the tangent points seen from the camera, its top and
// bottom the extreme projections of the front halves of its rims.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "heap_counter.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/hal/camera_model.hpp"
#include "touchline/mocks/scene_renderer.hpp"
#include "touchline/vision/ibdms.hpp"
#include "touchline/vision/pole_detector.hpp"
#include "touchline/vision/yuyv.hpp"

namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
namespace field = touchline::field;
namespace vision = touchline::vision;

namespace {

constexpr int kW = 320;
constexpr int kH = 240;
constexpr double kDeg = std::numbers::pi / 180.0;
const mocks::CameraMount kMount{0.05, 0.45};  // boards/sim-avbsls.toml, head_camera

field::Field avbsls_field() {
  return touchline::boards::load_field(std::string(TOUCHLINE_SOURCE_DIR) + "/boards/fields/robocup-kidsize-2009.toml");
}

// The test's own classification (the colour tables are another part of issue #8): each
// pixel gets the field colour nearest to it in RGB.
void classify_nearest(const std::vector<std::uint8_t>& rgb, vision::ClassImage& out) {
  const auto& names = field::color_names();
  std::vector<field::Rgb> colours;
  for (const auto& n : names) colours.push_back(*field::named_color(n));
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const std::uint8_t* p = &rgb[(static_cast<std::size_t>(v) * kW + u) * 3];
      int best = 0;
      long best_d = std::numeric_limits<long>::max();
      for (std::size_t i = 0; i < colours.size(); ++i) {
        const long dr = p[0] - colours[i].r, dg = p[1] - colours[i].g, db = p[2] - colours[i].b;
        const long d = dr * dr + dg * dg + db * db;
        if (d < best_d) {
          best_d = d;
          best = static_cast<int>(i);
        }
      }
      out.set(u, v, static_cast<vision::ColourClass>(1 + best));
    }
}

struct Truth {
  double left = 0, right = 0, top = 0, bottom = 0;  // silhouette box
  double f_h = 0, f_v = 0, centre_u = 0;
  std::vector<double> segment_rows;  // the axis's image row at each segment boundary, bottom up
};

// The pole's silhouette in the image, from its geometry alone.
Truth pole_truth(const field::Pole& pole, const mocks::CameraPose& cam, const hal::CameraIntrinsics& k) {
  auto pix = [&](double x, double y, double z) {
    const auto p = hal::project(k, mocks::to_camera_frame(cam, {x, y, z}));
    EXPECT_TRUE(p.has_value());
    return p.value_or(hal::Pixel{0, 0});
  };
  const double cx = cam.position[0], cy = cam.position[1];
  const double dx = pole.position[0] - cx, dy = pole.position[1] - cy;
  const double d = std::hypot(dx, dy), r = pole.radius_m, h = pole.height_m();
  const double heading = std::atan2(dy, dx), alpha = std::asin(r / d), t = std::sqrt(d * d - r * r);
  // The two tangent points (left of the camera's view: +alpha).
  std::array<hal::Pixel, 2> side_bottom, side_top;
  for (int s = 0; s < 2; ++s) {
    const double a = heading + (s == 0 ? alpha : -alpha);
    side_bottom[s] = pix(cx + t * std::cos(a), cy + t * std::sin(a), 0.0);
    side_top[s] = pix(cx + t * std::cos(a), cy + t * std::sin(a), h);
  }
  Truth out;
  for (std::size_t i = 0; i <= pole.segments.size(); ++i)
    out.segment_rows.push_back(pix(pole.position[0], pole.position[1], static_cast<double>(i) * pole.segment_height_m)[1]);
  out.top = 1e9;
  out.bottom = -1e9;
  for (int i = 0; i < 3600; ++i) {  // the rims' front halves
    const double a = heading + std::numbers::pi + (i / 3600.0 - 0.5) * std::numbers::pi;
    const double x = pole.position[0] + r * std::cos(a), y = pole.position[1] + r * std::sin(a);
    out.top = std::min(out.top, pix(x, y, h)[1]);
    out.bottom = std::max(out.bottom, pix(x, y, 0.0)[1]);
  }
  auto side_u = [&](int s, double v) {  // the side through its two ends, at row v
    const auto& b = side_bottom[s];
    const auto& a = side_top[s];
    return a[0] + (b[0] - a[0]) * (v - a[1]) / (b[1] - a[1]);
  };
  // The sides where they show: between the frame's top and bottom edges.
  const double vt = std::max(out.top, -0.5), vb = std::min(out.bottom, kH - 0.5);
  const double lt = side_u(0, vt), lb = side_u(0, vb), rt = side_u(1, vt), rb = side_u(1, vb);
  // Side 0 is on the camera's left, so the smaller u.
  out.left = std::min(lt, lb);
  out.right = std::max(rt, rb);
  out.f_h = ((rt - lt) + (rb - lb)) / 2.0;
  out.f_v = out.bottom - out.top;
  out.centre_u = (lt + lb + rt + rb) / 4.0;
  return out;
}

struct View {
  double distance_m;  // camera to the pole's axis, along the floor
  double bearing_deg;  // of the pole from the optical axis, left positive
  double tilt_deg;
};

struct Result {
  Truth truth;
  vision::PoleObservation seen;
};

// The robot placed so the camera is `distance` from the left pole (0, 2.4), the pole at
// `bearing` off its axis.
// The sim camera's YUYV encoding (mocks/src/sim_camera.cpp: BT.601 studio range in
// integers, two pixels sharing U and V), after Gaussian noise of `noise` levels per RGB
// channel; then each pixel classified by the field colour nearest in YUV (the colours
// encoded the same way), with the pair's chroma: the detector then sees what a colour
// table on a real YUYV frame would give it.
std::array<int, 3> yuv_of(int r, int g, int b) {
  return {16 + ((66 * r + 129 * g + 25 * b + 128) >> 8), 128 + ((-38 * 2 * r - 74 * 2 * g + 112 * 2 * b + 256) >> 9),
          128 + ((112 * 2 * r - 94 * 2 * g - 18 * 2 * b + 256) >> 9)};
}

void classify_noisy_yuyv(std::vector<std::uint8_t> rgb, double noise, std::uint64_t seed, vision::ClassImage& out) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  for (auto& c : rgb) c = static_cast<std::uint8_t>(std::clamp(std::lround(c + n(rng)), 0L, 255L));
  std::vector<std::uint8_t> yuyv(static_cast<std::size_t>(kW) * kH * 2);
  for (std::size_t i = 0; i + 1 < static_cast<std::size_t>(kW) * kH; i += 2) {
    const int r0 = rgb[3 * i], g0 = rgb[3 * i + 1], b0 = rgb[3 * i + 2];
    const int r1 = rgb[3 * i + 3], g1 = rgb[3 * i + 4], b1 = rgb[3 * i + 5];
    const int r = r0 + r1, g = g0 + g1, b = b0 + b1;
    yuyv[2 * i] = static_cast<std::uint8_t>(16 + ((66 * r0 + 129 * g0 + 25 * b0 + 128) >> 8));
    yuyv[2 * i + 1] = static_cast<std::uint8_t>(128 + ((-38 * r - 74 * g + 112 * b + 256) >> 9));
    yuyv[2 * i + 2] = static_cast<std::uint8_t>(16 + ((66 * r1 + 129 * g1 + 25 * b1 + 128) >> 8));
    yuyv[2 * i + 3] = static_cast<std::uint8_t>(128 + ((112 * r - 94 * g - 18 * b + 256) >> 9));
  }
  std::vector<std::array<int, 3>> colours;
  for (const auto& name : field::color_names()) {
    const auto c = *field::named_color(name);
    colours.push_back(yuv_of(c.r, c.g, c.b));
  }
  const vision::YuyvView view(yuyv.data(), kW, kH, static_cast<std::size_t>(kW) * 2);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const auto p = view.at(u, v);
      int best = 0;
      long best_d = std::numeric_limits<long>::max();
      for (std::size_t i = 0; i < colours.size(); ++i) {
        const long dy = p.y - colours[i][0], du = p.u - colours[i][1], dv = p.v - colours[i][2];
        const long d = dy * dy + du * du + dv * dv;
        if (d < best_d) {
          best_d = d;
          best = static_cast<int>(i);
        }
      }
      out.set(u, v, static_cast<vision::ColourClass>(1 + best));
    }
}

Result look(const mocks::SceneRenderer& renderer, const field::Pole& pole, vision::PoleDetector& detector,
            const View& view, double noise = -1.0) {
  const double heading = -std::numbers::pi / 2.0 - view.bearing_deg * kDeg;  // facing -y, toward the pole
  // Camera = robot + forward * heading; the pole at distance along (pole - camera) at bearing.
  const double to_pole = heading + view.bearing_deg * kDeg;
  const double cam_x = pole.position[0] - view.distance_m * std::cos(to_pole);
  const double cam_y = pole.position[1] - view.distance_m * std::sin(to_pole);
  const hal::Pose2 robot{cam_x - kMount.forward_m * std::cos(heading), cam_y - kMount.forward_m * std::sin(heading),
                         heading};
  const auto cam = mocks::camera_pose(robot, kMount, 0.0, view.tilt_deg * kDeg);
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(kW) * kH * 3);
  mocks::SceneBall ball;
  ball.visible = false;
  renderer.render(cam, ball, rgb);
  vision::ClassImage classes(kW, kH);
  if (noise < 0.0)
    classify_nearest(rgb, classes);
  else
    classify_noisy_yuyv(rgb, noise, static_cast<std::uint64_t>(view.distance_m * 1000 + view.bearing_deg * 10), classes);
  return {pole_truth(pole, cam, renderer.intrinsics()), detector.detect(classes)};
}

const field::Pole& left_pole(const field::Field& f) {
  for (const auto& p : f.poles)
    if (p.id == "left") return p;
  throw std::runtime_error("no left pole in the field file");
}

}  // namespace

TEST(PoleDetector, NearModeFeaturePointsWithinOnePixelOfTheTruth) {
  const auto f = avbsls_field();
  const auto& pole = left_pole(f);
  const auto k = hal::CameraIntrinsics::from_fov(kW, kH, 60.0 * kDeg);
  mocks::SceneRenderer renderer(f, k);
  const auto classes = vision::PoleDetector::segment_classes(pole);
  vision::PoleDetector detector(classes, kW, kH);

  int views = 0, found = 0, measured = 0, measured_cut = 0, flagged = 0;
  double worst_h = 0, worst_v = 0;
  for (double d : {0.5, 0.7, 1.0, 1.3, 1.6, 1.9})
    for (double bearing : {-18.0, -9.0, 0.0, 7.0, 16.0})
      for (double tilt : {0.0, -15.0, -25.0}) {
        const auto r = look(renderer, pole, detector, {d, bearing, tilt});
        SCOPED_TRACE(::testing::Message() << "d " << d << " bearing " << bearing << " tilt " << tilt);
        // In view: some of every segment (3 rows or more) in the frame.
        bool in_view = r.truth.right > 3 && r.truth.left < kW - 3;
        for (std::size_t s = 0; s + 1 < r.truth.segment_rows.size(); ++s)
          in_view = in_view && std::min(r.truth.segment_rows[s], double{kH}) - std::max(r.truth.segment_rows[s + 1], 0.0) >= 3.0;
        if (!in_view) continue;
        ++views;
        if (!r.seen.found) continue;
        ++found;
        const bool horizontally_clear = r.truth.left >= 33 && r.truth.right <= kW - 33;
        const bool horizontally_cut = r.truth.left < 31 || r.truth.right > kW - 31;
        const bool vertically_clear = r.truth.top >= 2 && r.truth.bottom <= kH - 2;
        const bool vertically_cut = r.truth.top < -0.01 || r.truth.bottom > kH - 1 + 0.01;
        if (horizontally_cut) {
          EXPECT_FALSE(r.seen.complete);
          EXPECT_FALSE(r.seen.f_h_measured);
          EXPECT_EQ(r.seen.f_h, 0.0);  // not measured
          if (!r.seen.complete) ++flagged;
          continue;
        }
        if (vertically_cut) {  // the paper's near mode: F_V lost to the frame, F_H measured
          EXPECT_FALSE(r.seen.complete);
          EXPECT_FALSE(r.seen.f_v_measured);
          EXPECT_EQ(r.seen.f_v, 0.0);
          if (!r.seen.complete) ++flagged;
          if (!horizontally_clear) continue;
          EXPECT_TRUE(r.seen.f_h_measured);
          // With the head level the sides are vertical, so the visible rows give the width.
          if (tilt == 0.0) {
            EXPECT_NEAR(r.seen.f_h, r.truth.f_h, 1.0);
            ++measured_cut;
            worst_h = std::max(worst_h, std::abs(r.seen.f_h - r.truth.f_h));
          }
          continue;
        }
        if (!horizontally_clear || !vertically_clear) continue;  // within a pixel of a margin: either answer
        EXPECT_TRUE(r.seen.complete);
        if (!r.seen.complete) continue;
        ++measured;
        EXPECT_NEAR(r.seen.f_h, r.truth.f_h, 1.0);
        EXPECT_NEAR(r.seen.f_v, r.truth.f_v, 1.0);
        EXPECT_NEAR(r.seen.centre.x, r.truth.centre_u, 1.0);
        EXPECT_NEAR(r.seen.centre.y, (r.truth.top + r.truth.bottom) / 2.0, 1.0);
        EXPECT_NEAR(r.seen.corners[0].y, r.truth.top, 0.75);
        EXPECT_NEAR(r.seen.corners[3].y, r.truth.bottom, 0.75);
        worst_h = std::max(worst_h, std::abs(r.seen.f_h - r.truth.f_h));
        worst_v = std::max(worst_v, std::abs(r.seen.f_v - r.truth.f_v));
      }
  std::printf("pole views %d, found %d, measured %d, F_H only (cut at top or bottom, head level) %d, flagged incomplete "
              "%d; worst |F_H error| %.3f px, |F_V error| %.3f px\n",
              views, found, measured, measured_cut, flagged, worst_h, worst_v);
  EXPECT_EQ(found, views);       // every pole in view is found
  EXPECT_GE(measured, 25);       // and most are complete and measured
  EXPECT_GE(flagged, 10);        // the grid does cut poles at the edges
  EXPECT_GE(measured_cut, 5);    // and near poles at the frame's bottom
}

TEST(PoleDetector, NoisyYuyvFramesFvWithinOnePixelFhWithinTwoAndAHalf) {
  // The sim camera's noise (2 levels) and its YUYV chroma, shared by each pixel pair. A
  // pair that straddles a side has a mixed colour, and a per-pixel colour classification
  // (the test's, as a colour table's would) drops it: each side can move in by a pixel, so
  // F_H is up to 2 px short (measured: 2.4 at worst). F_V, along the columns, is not
  // affected and holds within 1 pixel. The 1-pixel F_H of the issue holds on full-colour
  // frames (above); on YUYV it needs the edges from luma, which is not built.
  const auto f = avbsls_field();
  const auto& pole = left_pole(f);
  const auto k = hal::CameraIntrinsics::from_fov(kW, kH, 60.0 * kDeg);
  mocks::SceneRenderer renderer(f, k);
  vision::PoleDetector detector(vision::PoleDetector::segment_classes(pole), kW, kH);
  int measured = 0;
  double worst_h = 0, worst_v = 0;
  for (double d : {1.3, 1.6, 1.9})
    for (double bearing : {-9.0, 0.0, 7.0})
      for (double tilt : {0.0, -15.0}) {
        const auto r = look(renderer, pole, detector, {d, bearing, tilt}, 2.0);
        SCOPED_TRACE(::testing::Message() << "d " << d << " bearing " << bearing << " tilt " << tilt);
        ASSERT_TRUE(r.seen.found);
        ASSERT_TRUE(r.seen.complete);
        ++measured;
        EXPECT_NEAR(r.seen.f_h, r.truth.f_h, 2.5);
        EXPECT_LE(r.seen.f_h, r.truth.f_h + 1.0);  // short, never long
        EXPECT_NEAR(r.seen.f_v, r.truth.f_v, 1.0);
        worst_h = std::max(worst_h, std::abs(r.seen.f_h - r.truth.f_h));
        worst_v = std::max(worst_v, std::abs(r.seen.f_v - r.truth.f_v));
      }
  std::printf("noisy YUYV: %d views, worst |F_H error| %.3f px, |F_V error| %.3f px\n", measured, worst_h, worst_v);
}

TEST(PoleDetector, TheOtherPolesOrderIsNotThisPole) {
  const auto f = avbsls_field();
  const auto& pole = left_pole(f);  // yellow-blue-yellow
  const auto k = hal::CameraIntrinsics::from_fov(kW, kH, 60.0 * kDeg);
  mocks::SceneRenderer renderer(f, k);
  field::Pole right;
  for (const auto& p : f.poles)
    if (p.id == "right") right = p;
  vision::PoleDetector wrong_order(vision::PoleDetector::segment_classes(right), kW, kH);
  const auto r = look(renderer, pole, wrong_order, {1.3, 0.0, -15.0});
  EXPECT_FALSE(r.seen.found);
  vision::PoleDetector right_order(vision::PoleDetector::segment_classes(pole), kW, kH);
  EXPECT_TRUE(look(renderer, pole, right_order, {1.3, 0.0, -15.0}).seen.found);
}

TEST(PoleDetector, EdgeMarginIsThePapers32Pixels) {
  // A pole drawn straight into a class image: yellow-blue-yellow, 20 px wide, 60 rows.
  const auto y = *vision::colour_class_named("yellow"), b = *vision::colour_class_named("blue");
  const std::array<vision::ColourClass, 3> segs{y, b, y};
  vision::PoleDetector detector(segs, kW, kH);
  auto draw = [&](int u0) {
    vision::ClassImage img(kW, kH);
    for (int v = 100; v < 160; ++v)
      for (int u = u0; u < u0 + 20; ++u) img.set(u, v, v < 120 || v >= 140 ? y : b);
    return detector.detect(img);
  };
  vision::ClassImage img(kW, kH);
  for (int v = 100; v < 160; ++v)
    for (int u = 100; u < 120; ++u) img.set(u, v, v < 120 || v >= 140 ? y : b);
  const auto before = touchline::testing::heap_allocations();
  const auto seen = detector.detect(img);
  EXPECT_EQ(touchline::testing::heap_allocations(), before);  // per frame, nothing allocated
  EXPECT_TRUE(seen.complete);
  const auto inside = draw(32);
  ASSERT_TRUE(inside.found);
  EXPECT_TRUE(inside.complete);
  EXPECT_NEAR(inside.f_h, 20.0, 1e-9);
  EXPECT_NEAR(inside.f_v, 60.0, 1e-9);
  EXPECT_NEAR(inside.centre.x, 41.5, 1e-9);
  EXPECT_NEAR(inside.centre.y, 129.5, 1e-9);
  const auto near_edge = draw(31);
  ASSERT_TRUE(near_edge.found);
  EXPECT_FALSE(near_edge.complete);
  EXPECT_EQ(near_edge.f_h, 0.0);
  EXPECT_FALSE(draw(kW - 32 - 20 + 1).complete);
  EXPECT_TRUE(draw(kW - 32 - 20).complete);
}

TEST(PoleDetector, RejectsBadSetUp) {
  EXPECT_THROW(vision::PoleDetector({}, kW, kH), std::invalid_argument);
  const std::array<vision::ColourClass, 1> one{*vision::colour_class_named("blue")};
  EXPECT_THROW(vision::PoleDetector(one, 0, kH), std::invalid_argument);
  const std::array<vision::ColourClass, 1> unknown{vision::kUnknown};
  EXPECT_THROW(vision::PoleDetector(unknown, kW, kH), std::invalid_argument);
  field::Pole p;
  p.id = "odd";
  p.segment_names = {"mauve"};
  EXPECT_THROW(vision::PoleDetector::segment_classes(p), std::invalid_argument);
}

// The AVBSLS intrinsic-parameter procedure (vision/ibdms.hpp), first on the paper's own
// Tables 4 and 5, then on F_H and F_V the pole detector measures in rendered frames at
// known distances, where the camera's view angles are known.

TEST(Ibdms, ThePapersTablesGiveItsParameters) {
  // Table 4 (near mode, D_H(max) in cm at 30..190 cm) and Table 5 (D_V(max), 190..400 cm),
  // turned back into pixel lengths by eqs 8 and 9 (F = F_max D_S / D_max).
  const std::vector<double> dh{46, 58, 69, 81, 94, 105, 116, 128, 139, 151, 165, 173, 182, 193, 204, 217, 231};
  const std::vector<double> dv{172, 180, 189, 195, 206, 218, 225, 232, 240, 248, 257,
                               267, 277, 288, 300, 313, 320, 327, 335, 343, 351, 360};
  std::vector<vision::IbdmsSample> h, v;
  for (std::size_t i = 0; i < dh.size(); ++i) h.push_back({30.0 + 10.0 * static_cast<double>(i), 320.0 * 20.0 / dh[i]});
  for (std::size_t i = 0; i < dv.size(); ++i) v.push_back({190.0 + 10.0 * static_cast<double>(i), 240.0 * 60.0 / dv[i]});
  const auto ah = vision::ibdms_axis(h, 320.0, 20.0);
  const auto av = vision::ibdms_axis(v, 240.0, 60.0);
  std::printf("paper's tables: cot(theta_H/2) %.3f (paper 1.709), cot(theta_V/2) %.3f (paper 2.29), D_OP %.2f cm and "
              "%.2f cm, mean %.2f (paper 7.87)\n",
              ah.cot_half_angle, av.cot_half_angle, ah.d_op_cm, av.d_op_cm, (ah.d_op_cm + av.d_op_cm) / 2.0);
  EXPECT_EQ(ah.pairs, 16);
  EXPECT_NEAR(ah.cot_half_angle, 1.709, 0.05 * 1.709);
  EXPECT_NEAR(av.cot_half_angle, 2.29, 0.05 * 2.29);
  // The distance back from a table entry, with that axis's D_OP: within a few cm.
  EXPECT_NEAR(ah.distance_cm(320.0 * 20.0 / 128.0, ah.d_op_cm), 100.0, 5.0);
  EXPECT_NEAR(av.distance_cm(240.0 * 60.0 / 267.0, av.d_op_cm), 300.0, 8.0);
}

TEST(Ibdms, RecoversTheRenderedCamerasViewAngles) {
  const auto f = avbsls_field();
  const auto& pole = left_pole(f);
  const auto k = hal::CameraIntrinsics::from_fov(kW, kH, 60.0 * kDeg);
  mocks::SceneRenderer renderer(f, k);
  vision::PoleDetector detector(vision::PoleDetector::segment_classes(pole), kW, kH);
  // D_K: from the robot's centre to the pole's near surface, as one would tape it. The
  // camera is 5 cm ahead of the centre and the pole's axis 10 cm behind its surface. The
  // renderer has no anti-aliasing, so a centred pole's F_H is a whole (even) number of
  // pixels; each length is the mean over seven views panned by up to 2 degrees, which puts
  // the pole's edges at different sub-pixel phases (the width grows by 1/cos^2, 0.1 % at 2
  // degrees).
  struct Lengths {
    double seen = 0.0;   // by the detector
    double truth = 0.0;  // from the pole's geometry
  };
  auto measure = [&](double d_k_cm, bool vertical) {
    const double axis_from_camera = (d_k_cm / 100.0) + pole.radius_m - kMount.forward_m;
    Lengths out;
    for (int i = -3; i <= 3; ++i) {
      const auto r = look(renderer, pole, detector, {axis_from_camera, 2.0 * i / 3.0, 0.0});
      EXPECT_TRUE(r.seen.complete) << d_k_cm << " cm";
      out.seen += (vertical ? r.seen.f_v : r.seen.f_h) / 7.0;
      out.truth += (vertical ? r.truth.f_v : r.truth.f_h) / 7.0;
    }
    return out;
  };
  std::vector<vision::IbdmsSample> h, v, h_true, v_true;
  for (double d = 120.0; d <= 250.0; d += 20.0) {
    const auto l = measure(d, false);
    h.push_back({d, l.seen});
    h_true.push_back({d, l.truth});
  }
  for (double d = 200.0; d <= 400.0; d += 25.0) {
    const auto l = measure(d, true);
    v.push_back({d, l.seen});
    v_true.push_back({d, l.truth});
  }
  const double true_v = 2.0 * std::atan((kH / 2.0) / k.fy);

  // The method itself, on the exact lengths: both the paper's averages (eqs 21-23) and the
  // fitted line give the camera's angles, and D_OP is where the optical centre is. It is
  // 5 cm nearer the pole than the robot's centre; F_V comes from the pole's near surface,
  // so D_OP(V) is -5 cm; F_H from the silhouette's tangent points, about the axis 10 cm
  // further, so D_OP(H) is +5 cm less r^2 / 2d (0.3 cm).
  for (const auto& [ah, av] : {std::pair{vision::ibdms_axis(h_true, kW, 20.0), vision::ibdms_axis(v_true, kH, 60.0)},
                               std::pair{vision::ibdms_axis_fit(h_true, kW, 20.0), vision::ibdms_axis_fit(v_true, kH, 60.0)}}) {
    EXPECT_NEAR(ah.angle_rad / kDeg, 60.0, 0.1);
    EXPECT_NEAR(av.angle_rad / kDeg, true_v / kDeg, 0.1);
    EXPECT_NEAR(ah.d_op_cm, 4.7, 0.5);
    EXPECT_NEAR(av.d_op_cm, -5.0, 0.5);
  }

  // On the detector's lengths, whole pixels in the vertical (the renderer has no
  // anti-aliasing): the paper's pair averages are thrown off by each pair's quantisation,
  // the fit much less.
  const auto ph = vision::ibdms_axis(h, kW, 20.0);
  const auto pv = vision::ibdms_axis(v, kH, 60.0);
  const auto ah = vision::ibdms_axis_fit(h, kW, 20.0);
  const auto av = vision::ibdms_axis_fit(v, kH, 60.0);
  std::printf("rendered, eqs 21-23: theta_H %.2f deg (true 60.00), theta_V %.2f deg (true %.2f), D_OP(H) %.2f cm, "
              "D_OP(V) %.2f cm\n",
              ph.angle_rad / kDeg, pv.angle_rad / kDeg, true_v / kDeg, ph.d_op_cm, pv.d_op_cm);
  std::printf("rendered, fitted:    theta_H %.2f deg, theta_V %.2f deg, D_OP(H) %.2f cm, D_OP(V) %.2f cm\n",
              ah.angle_rad / kDeg, av.angle_rad / kDeg, ah.d_op_cm, av.d_op_cm);
  EXPECT_NEAR(ph.angle_rad / kDeg, 60.0, 2.0);
  EXPECT_NEAR(ah.angle_rad / kDeg, 60.0, 1.5);
  EXPECT_NEAR(av.angle_rad / kDeg, true_v / kDeg, 1.5);
  // Distances the calibration did not see, back from the detector's F_H and F_V: within 4 %.
  for (double d : {135.0, 175.0, 225.0}) EXPECT_NEAR(ah.distance_cm(measure(d, false).seen, ah.d_op_cm), d, 0.04 * d);
  for (double d : {215.0, 290.0, 365.0}) EXPECT_NEAR(av.distance_cm(measure(d, true).seen, av.d_op_cm), d, 0.04 * d);
}

TEST(Ibdms, BadSamplesAreRefused) {
  const std::vector<vision::IbdmsSample> one{{100.0, 50.0}};
  EXPECT_THROW(vision::ibdms_axis(one, 320, 20), std::invalid_argument);
  const std::vector<vision::IbdmsSample> same{{100.0, 50.0}, {100.0, 40.0}};
  EXPECT_THROW(vision::ibdms_axis(same, 320, 20), std::invalid_argument);
  const std::vector<vision::IbdmsSample> growing{{100.0, 40.0}, {200.0, 50.0}};  // bigger when further
  EXPECT_THROW(vision::ibdms_axis(growing, 320, 20), std::invalid_argument);
  const std::vector<vision::IbdmsSample> zero{{100.0, 0.0}, {200.0, 50.0}};
  EXPECT_THROW(vision::ibdms_axis(zero, 320, 20), std::invalid_argument);
}
