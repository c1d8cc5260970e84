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
#include "touchline/boards/vision_config.hpp"
#include "touchline/hal/camera_model.hpp"
#include "touchline/mocks/scene_renderer.hpp"
#include "touchline/vision/colour_space.hpp"
#include "touchline/vision/colour_table.hpp"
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

// The camera `distance` from the left pole (0, 2.4), the pole at `bearing` off its axis,
// and the frame the renderer draws from there.
struct Shot {
  mocks::CameraPose cam;
  std::vector<std::uint8_t> rgb;
};

Shot shoot(const mocks::SceneRenderer& renderer, const field::Pole& pole, const View& view) {
  const double heading = -std::numbers::pi / 2.0 - view.bearing_deg * kDeg;  // facing -y, toward the pole
  // Camera = robot + forward * heading; the pole at distance along (pole - camera) at bearing.
  const double to_pole = heading + view.bearing_deg * kDeg;
  const double cam_x = pole.position[0] - view.distance_m * std::cos(to_pole);
  const double cam_y = pole.position[1] - view.distance_m * std::sin(to_pole);
  const hal::Pose2 robot{cam_x - kMount.forward_m * std::cos(heading), cam_y - kMount.forward_m * std::sin(heading),
                         heading};
  Shot out{mocks::camera_pose(robot, kMount, 0.0, view.tilt_deg * kDeg),
           std::vector<std::uint8_t>(static_cast<std::size_t>(kW) * kH * 3)};
  mocks::SceneBall ball;
  ball.visible = false;
  renderer.render(out.cam, ball, out.rgb);
  return out;
}

// A full-colour frame, classified by the nearest field colour.
Result look(const mocks::SceneRenderer& renderer, const field::Pole& pole, vision::PoleDetector& detector,
            const View& view) {
  const auto shot = shoot(renderer, pole, view);
  vision::ClassImage classes(kW, kH);
  classify_nearest(shot.rgb, classes);
  return {pole_truth(pole, shot.cam, renderer.intrinsics()), detector.detect(classes)};
}

// What the sim camera delivers (mocks/src/sim_camera.cpp): Gaussian noise of `noise`
// levels per RGB channel, then YUYV (BT.601 studio range, two pixels sharing U and V).
std::vector<std::uint8_t> noisy_yuyv(std::vector<std::uint8_t> rgb, double noise, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  for (auto& c : rgb) c = static_cast<std::uint8_t>(std::clamp(std::lround(c + n(rng)), 0L, 255L));
  std::vector<std::uint8_t> yuyv(static_cast<std::size_t>(kW) * kH * 2);
  vision::encode_yuyv(rgb, kW, kH, yuyv);
  return yuyv;
}

// Where a view's pole is, from the truth, and so what the detector must say of it.
enum class ViewKind {
  out_of_view,           // some segment shows in fewer than 3 rows
  cut_at_side,           // within 31 px of the left or right edge: flagged, nothing measured
  cut_top_bottom,        // cut by the top or bottom row (near mode): flagged, F_H only
  cut_top_bottom_margin, // the same, within a pixel of the side margin: F_H either way
  near_margin,           // within a pixel of a margin: either answer
  clear,                 // complete: F_H, F_V, the centre measured
};

ViewKind kind_of(const Truth& t) {
  bool in_view = t.right > 3 && t.left < kW - 3;
  for (std::size_t s = 0; s + 1 < t.segment_rows.size(); ++s)
    in_view = in_view && std::min(t.segment_rows[s], double{kH}) - std::max(t.segment_rows[s + 1], 0.0) >= 3.0;
  if (!in_view) return ViewKind::out_of_view;
  const bool horizontally_clear = t.left >= 33 && t.right <= kW - 33;
  const bool horizontally_cut = t.left < 31 || t.right > kW - 31;
  const bool vertically_clear = t.top >= 2 && t.bottom <= kH - 2;
  const bool vertically_cut = t.top < -0.01 || t.bottom > kH - 1 + 0.01;
  if (horizontally_cut) return ViewKind::cut_at_side;
  if (vertically_cut) return horizontally_clear ? ViewKind::cut_top_bottom : ViewKind::cut_top_bottom_margin;
  if (!horizontally_clear || !vertically_clear) return ViewKind::near_margin;
  return ViewKind::clear;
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
        const ViewKind kind = kind_of(r.truth);
        if (kind == ViewKind::out_of_view) continue;
        ++views;
        if (!r.seen.found) continue;
        ++found;
        EXPECT_EQ(r.seen.luma_sides, 0);  // no YUYV frame given
        if (kind == ViewKind::cut_at_side) {
          EXPECT_FALSE(r.seen.complete);
          EXPECT_FALSE(r.seen.f_h_measured);
          EXPECT_EQ(r.seen.f_h, 0.0);  // not measured
          if (!r.seen.complete) ++flagged;
          continue;
        }
        if (kind == ViewKind::cut_top_bottom || kind == ViewKind::cut_top_bottom_margin) {
          // The paper's near mode: F_V lost to the frame, F_H measured.
          EXPECT_FALSE(r.seen.complete);
          EXPECT_FALSE(r.seen.f_v_measured);
          EXPECT_EQ(r.seen.f_v, 0.0);
          if (!r.seen.complete) ++flagged;
          if (kind == ViewKind::cut_top_bottom_margin) continue;
          EXPECT_TRUE(r.seen.f_h_measured);
          // With the head level the sides are vertical, so the visible rows give the width.
          if (tilt == 0.0) {
            EXPECT_NEAR(r.seen.f_h, r.truth.f_h, 1.0);
            ++measured_cut;
            worst_h = std::max(worst_h, std::abs(r.seen.f_h - r.truth.f_h));
          }
          continue;
        }
        if (kind == ViewKind::near_margin) continue;  // either answer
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

TEST(PoleDetector, NoisyYuyvFramesLumaSidesPutFhAndFvWithinOnePixel) {
  // The frames the sim-avbsls camera delivers (its noise, 2 levels, and its YUYV chroma,
  // shared by each pixel pair), classified by the board's own colour table (its [vision]
  // H,S boxes), over the same near-mode grid as above. From the classes alone a pair that
  // straddles a side has a mixed colour, so the side is quantised to pixel pairs: F_H
  // comes out up to 2.4 px short. With each row's sides taken from luma (per pixel),
  // F_H and F_V are within 1 pixel; both are measured here on the same frames.
  const std::string board_file = std::string(TOUCHLINE_SOURCE_DIR) + "/boards/sim-avbsls.toml";
  const auto board = touchline::boards::load_board(board_file);
  const auto* camera = board.device("head_camera");
  ASSERT_NE(camera, nullptr);
  // This file's camera constants are the board's.
  ASSERT_EQ(camera->role_params.integer("width"), kW);
  ASSERT_EQ(camera->role_params.integer("height"), kH);
  ASSERT_EQ(camera->role_params.number("hfov_deg"), 60.0);
  ASSERT_EQ(camera->role_params.number("mount_height_m"), kMount.height_m);
  ASSERT_EQ(camera->role_params.number("mount_forward_m"), kMount.forward_m);
  const double noise = camera->backend_params.number("noise");
  ASSERT_EQ(noise, 2.0);
  const auto table = touchline::boards::vision_table(board);

  const auto f = avbsls_field();
  const auto& pole = left_pole(f);
  mocks::SceneRenderer renderer(f, touchline::boards::vision_camera(board, "head_camera"));
  vision::PoleDetector detector(vision::PoleDetector::segment_classes(pole), kW, kH);

  struct Worst {
    double h = 0, v = 0;
    void add(double eh, double ev) {
      h = std::max(h, std::abs(eh));
      v = std::max(v, std::abs(ev));
    }
  };
  Worst classes_only, with_luma;
  int views = 0, found = 0, measured = 0, measured_cut = 0, sides = 0, luma_sides = 0;
  vision::ClassImage classes(kW, kH);
  std::uint64_t seed = 1;
  for (double d : {0.5, 0.7, 1.0, 1.3, 1.6, 1.9})
    for (double bearing : {-18.0, -9.0, 0.0, 7.0, 16.0})
      for (double tilt : {0.0, -15.0, -25.0}) {
        SCOPED_TRACE(::testing::Message() << "d " << d << " bearing " << bearing << " tilt " << tilt);
        const auto shot = shoot(renderer, pole, {d, bearing, tilt});
        const auto truth = pole_truth(pole, shot.cam, renderer.intrinsics());
        const ViewKind kind = kind_of(truth);
        if (kind == ViewKind::out_of_view) continue;
        ++views;
        const auto yuyv = noisy_yuyv(shot.rgb, noise, seed++);
        const vision::YuyvView frame(yuyv.data(), kW, kH, static_cast<std::size_t>(kW) * 2);
        table.classify(frame, classes);
        const auto before = detector.detect(classes);
        const auto after = detector.detect(classes, frame);
        if (!after.found) continue;
        ++found;
        // The luma moves the sides only: what is found, its box and flags are the classes'.
        EXPECT_EQ(before.found, after.found);
        EXPECT_EQ(before.complete, after.complete);
        EXPECT_EQ(before.f_h_measured, after.f_h_measured);
        EXPECT_EQ(before.box_u0, after.box_u0);
        EXPECT_EQ(before.box_v1, after.box_v1);
        EXPECT_EQ(before.luma_sides, 0);
        if (kind == ViewKind::cut_top_bottom && tilt == 0.0) {  // near mode: F_H over the visible rows
          EXPECT_TRUE(after.f_h_measured);
          EXPECT_FALSE(after.f_v_measured);
          EXPECT_NEAR(after.f_h, truth.f_h, 1.0);
          classes_only.add(before.f_h - truth.f_h, 0.0);
          with_luma.add(after.f_h - truth.f_h, 0.0);
          ++measured_cut;
        } else if (kind == ViewKind::clear) {
          EXPECT_TRUE(after.complete);
          if (!after.complete) continue;
          EXPECT_NEAR(after.f_h, truth.f_h, 1.0);
          EXPECT_NEAR(after.f_v, truth.f_v, 1.0);
          EXPECT_NEAR(after.centre.x, truth.centre_u, 1.0);
          EXPECT_NEAR(after.centre.y, (truth.top + truth.bottom) / 2.0, 1.0);
          classes_only.add(before.f_h - truth.f_h, before.f_v - truth.f_v);
          with_luma.add(after.f_h - truth.f_h, after.f_v - truth.f_v);
          ++measured;
        } else {
          continue;
        }
        sides += 2 * (after.box_v1 - after.box_v0 + 1);
        luma_sides += after.luma_sides;
      }
  std::printf("noisy YUYV, board's table: views %d, found %d, measured %d, F_H only %d; worst |F_H error| %.3f px "
              "from the classes, %.3f px with luma; worst |F_V error| %.3f px, %.3f px; sides placed by luma %d of %d\n",
              views, found, measured, measured_cut, classes_only.h, with_luma.h, classes_only.v, with_luma.v, luma_sides,
              sides);
  EXPECT_EQ(found, views);
  EXPECT_GE(measured, 25);
  EXPECT_GE(measured_cut, 5);
  EXPECT_LT(with_luma.h, 1.0);
  EXPECT_LT(with_luma.v, 1.0);
  // The classes alone miss by more: without the luma this test fails.
  EXPECT_GT(classes_only.h, 1.5);
  // Against the sky, the carpet and the floor beyond, every side has the contrast.
  EXPECT_GE(luma_sides, 0.95 * sides);
}

// A yellow-blue-yellow pole drawn straight into an RGB frame over a flat background, its
// sides at fractional columns (a pixel on a side takes the colours in proportion to its
// area on each, as a lens's blur would give), then YUYV-encoded and classified by the
// sim-avbsls board's table.
struct Drawn {
  std::vector<std::uint8_t> yuyv;
  vision::ClassImage classes{kW, kH};
  vision::YuyvView frame() const { return {yuyv.data(), kW, kH, static_cast<std::size_t>(kW) * 2}; }
};

Drawn draw_pole(double left, double right, field::Rgb background, const vision::ColourTable& table) {
  constexpr int kTop = 60, kRows = 120;  // three segments of 40 rows
  const field::Rgb yellow = *field::named_color("yellow"), blue = *field::named_color("blue");
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(kW) * kH * 3);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const bool on_rows = v >= kTop && v < kTop + kRows;
      const double cover = on_rows ? std::clamp(std::min(u + 0.5, right) - std::max(u - 0.5, left), 0.0, 1.0) : 0.0;
      const field::Rgb& pole = (v - kTop) / 40 == 1 ? blue : yellow;
      std::uint8_t* p = &rgb[(static_cast<std::size_t>(v) * kW + u) * 3];
      p[0] = static_cast<std::uint8_t>(std::lround(cover * pole.r + (1 - cover) * background.r));
      p[1] = static_cast<std::uint8_t>(std::lround(cover * pole.g + (1 - cover) * background.g));
      p[2] = static_cast<std::uint8_t>(std::lround(cover * pole.b + (1 - cover) * background.b));
    }
  Drawn out;
  out.yuyv.resize(static_cast<std::size_t>(kW) * kH * 2);
  vision::encode_yuyv(rgb, kW, kH, out.yuyv);
  table.classify(out.frame(), out.classes);
  return out;
}

vision::ColourTable avbsls_table() {
  return touchline::boards::vision_table(
      touchline::boards::load_board(std::string(TOUCHLINE_SOURCE_DIR) + "/boards/sim-avbsls.toml"));
}

TEST(PoleDetector, LumaPlacesBlurredSidesBetweenPixels) {
  // Against a dark background (luma 16: yellow steps by 169 levels, blue by 68), sides at
  // every quarter-pixel phase: the luma's sides follow them, the classes' do not.
  const auto table = avbsls_table();
  const auto y = *vision::colour_class_named("yellow"), b = *vision::colour_class_named("blue");
  const std::array<vision::ColourClass, 3> segs{y, b, y};
  vision::PoleDetector detector(segs, kW, kH);
  double worst_luma = 0, worst_classes = 0;
  for (double phase : {0.0, 0.25, 0.5, 0.75})
    for (double width : {24.0, 30.4, 35.7}) {
      const double left = 100.0 + phase, right = left + width;
      SCOPED_TRACE(::testing::Message() << "left " << left << " right " << right);
      const auto drawn = draw_pole(left, right, {0, 0, 0}, table);
      const auto after = detector.detect(drawn.classes, drawn.frame());
      const auto before = detector.detect(drawn.classes);
      ASSERT_TRUE(after.complete);
      EXPECT_EQ(after.luma_sides, 2 * 120);  // every row's sides
      EXPECT_NEAR(after.f_h, width, 0.05);  // the mixed pixel's colour is rounded to a level
      EXPECT_NEAR(after.centre.x, (left + right) / 2.0, 0.05);
      EXPECT_NEAR(after.f_v, 120.0, 1e-9);  // the rows are the classes'
      worst_luma = std::max(worst_luma, std::abs(after.f_h - width));
      worst_classes = std::max(worst_classes, std::abs(before.f_h - width));
    }
  std::printf("blurred sides: worst |F_H error| %.3f px from the classes, %.3f px with luma\n", worst_classes,
              worst_luma);
  EXPECT_GT(worst_classes, 0.5);
}

TEST(PoleDetector, TooLittleLumaContrastKeepsTheClassBoundary) {
  // A grey wall as bright as the yellow (luma 185 both): the yellow rows have no luma
  // step and keep their class boundaries; the blue rows (luma 84) are refined.
  const auto table = avbsls_table();
  const auto y = *vision::colour_class_named("yellow"), b = *vision::colour_class_named("blue");
  const std::array<vision::ColourClass, 3> segs{y, b, y};
  vision::PoleDetector detector(segs, kW, kH);
  const field::Rgb grey{197, 197, 197};
  const auto drawn = draw_pole(100.5, 130.5, grey, table);
  const auto frame = drawn.frame();
  ASSERT_EQ(frame.at(50, 100).y, frame.at(115, 70).y);  // wall and yellow: one luma
  const auto after = detector.detect(drawn.classes, frame);
  const auto before = detector.detect(drawn.classes);
  ASSERT_TRUE(after.complete);
  EXPECT_EQ(after.luma_sides, 2 * 40);  // the blue segment's rows only
  // A pole of one luma with its background is not refined at all: the classes' answer.
  vision::PoleDetectorConfig config;
  config.min_luma_step = 256;  // no step is big enough
  vision::PoleDetector never(segs, kW, kH, config);
  const auto kept = never.detect(drawn.classes, frame);
  EXPECT_EQ(kept.luma_sides, 0);
  EXPECT_EQ(kept.f_h, before.f_h);
  EXPECT_EQ(kept.centre.x, before.centre.x);
  std::printf("yellow on a wall of its luma: F_H %.3f px from the classes, %.3f px with luma on the blue rows "
              "(true 30)\n",
              before.f_h, after.f_h);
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
  const std::vector<std::uint8_t> yuyv(static_cast<std::size_t>(kW) * kH * 2, 128);
  const vision::YuyvView frame(yuyv.data(), kW, kH, static_cast<std::size_t>(kW) * 2);
  const auto before = touchline::testing::heap_allocations();
  const auto seen = detector.detect(img);
  const auto seen_yuyv = detector.detect(img, frame);
  EXPECT_EQ(touchline::testing::heap_allocations(), before);  // per frame, nothing allocated
  EXPECT_TRUE(seen_yuyv.complete);
  EXPECT_EQ(seen_yuyv.luma_sides, 0);  // a flat frame: no luma step, the class boundaries
  EXPECT_EQ(seen_yuyv.f_h, seen.f_h);
  const vision::YuyvView smaller(yuyv.data(), kW - 2, kH, static_cast<std::size_t>(kW) * 2);
  EXPECT_FALSE(detector.detect(img, smaller).found);  // not the class image's frame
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
  vision::PoleDetectorConfig no_step;
  no_step.min_luma_step = 0;
  EXPECT_THROW(vision::PoleDetector(one, kW, kH, no_step), std::invalid_argument);
  vision::PoleDetectorConfig no_search;
  no_search.luma_search_px = -1;
  EXPECT_THROW(vision::PoleDetector(one, kW, kH, no_search), std::invalid_argument);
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
