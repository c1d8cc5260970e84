// The ERSOW robot's omni L-corner stage (vision/omni_l_corners.hpp) on rendered frames of the
// msl-ersow field through the sim-ersow board's mirror, goals included (the robot's own view):
// both corners of line C found at the pixels the mirror shows them at, with their radius
// (eq. 1), bearing (eq. 2) and arms; nothing taken for an L where the field has none; and
// process() allocates nothing.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <vector>

#include "heap_counter.hpp"
#include "vision_frames.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/omni_camera.hpp"
#include "touchline/boards/vision_config.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/vision/colour_class.hpp"
#include "touchline/vision/omni_l_corners.hpp"
#include "touchline/vision/radial_distance_fit.hpp"

namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
namespace field = touchline::field;
namespace vision = touchline::vision;
namespace boards = touchline::boards;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

const boards::Board& board() {
  static const boards::Board b = boards::load_board(TOUCHLINE_SOURCE_DIR "/boards/sim-ersow.toml");
  return b;
}
const boards::OmniCameraModel& camera() {
  static const auto c = boards::omni_camera_model(board());
  return c;
}

vision::OmniLCornerStage make_stage() {
  return vision::OmniLCornerStage(camera().intrinsics, camera().viewpoint_height_m, boards::vision_table(board()),
                                  vision::colour_class_named("white").value());
}

// The frame the robot's omni camera takes at `robot` (it must outlive its view).
struct Frame {
  std::vector<std::uint8_t> yuyv;
  hal::FrameView view() const {
    return touchline::testing::yuyv_view(yuyv, camera().intrinsics.width, camera().intrinsics.height, 7,
                                         hal::Timestamp::from_seconds(3.25));
  }
};
Frame render(const hal::Pose2& robot, std::uint64_t seed) {
  return {touchline::testing::omni_yuyv_frame(board().field.model, camera().intrinsics, camera().viewpoint_height_m,
                                              robot, seed)};
}

// Where a field point is in the robot's frame, and the omni pixel the mirror shows it at.
struct Truth {
  double ahead_m, left_m;
  hal::Pixel pixel;
};
Truth truth(const hal::Pose2& robot, const std::array<double, 2>& p) {
  const double dx = p[0] - robot.x_m, dy = p[1] - robot.y_m;
  const double c = std::cos(robot.theta_rad), s = std::sin(robot.theta_rad);
  const double ahead = c * dx + s * dy, left = -s * dx + c * dy;
  const auto px = hal::project(camera().intrinsics, {left, -ahead, camera().viewpoint_height_m});
  return {ahead, left, px.value()};
}

TEST(OmniLCorners, FindsLineCsCornersAtTheirPixels) {
  // Stops in front of the east goal's line C and in its penalty area, as the sim-ersow route's,
  // at several headings: both corners within 1.5 m to 2.6 m. Measured: all 16 found, at most
  // 2.1 px from their true pixels, bearings within 0.5 degrees, arms within 2.8 degrees.
  const hal::Pose2 poses[] = {{7.5, 0.0, 0.0},  {7.2, 0.5, 0.4},   {7.9, -0.5, -0.3}, {7.0, -0.3, 2.5},
                              {7.6, 0.3, -2.0}, {7.35, 0.1, 1.57}, {7.8, 0.4, 3.0},   {7.15, -0.45, -1.2}};
  auto stage = make_stage();
  const auto& corners = board().field.model.corners;
  int found = 0, expected = 0;
  double worst_px = 0.0, worst_bearing = 0.0, worst_arm = 0.0;
  std::uint64_t seed = 1;
  for (const auto& robot : poses) {
    const Frame f = render(robot, seed++);
    vision::OmniPercepts out;
    stage.process(f.view(), out);
    ASSERT_TRUE(out.processed);
    EXPECT_EQ(out.sequence, 7u);
    EXPECT_EQ(out.capture_time, hal::Timestamp::from_seconds(3.25));
    for (const auto& c : corners) {
      if (c.position[0] < 0.0) continue;  // the west goal's: out of reach
      ++expected;
      const Truth t = truth(robot, c.position);
      const vision::OmniCorner* best = nullptr;
      double best_px = 1e9;
      for (std::size_t i = 0; i < out.corner_count; ++i) {
        const double d = std::hypot(out.corners[i].pixel[0] - t.pixel[0], out.corners[i].pixel[1] - t.pixel[1]);
        if (d < best_px) {
          best_px = d;
          best = &out.corners[i];
        }
      }
      ASSERT_NE(best, nullptr) << c.id << " from (" << robot.x_m << ", " << robot.y_m << ")";
      EXPECT_LT(best_px, 2.5) << c.id << " from (" << robot.x_m << ", " << robot.y_m << ", " << robot.theta_rad << ")";
      if (best_px >= 2.5) continue;
      ++found;
      worst_px = std::max(worst_px, best_px);
      // Eqs. 1-2 on the pixel: the radius from the mirror centre, the bearing of the corner.
      const double du = best->pixel[0] - camera().intrinsics.cx, dv = best->pixel[1] - camera().intrinsics.cy;
      EXPECT_NEAR(best->radius_px, std::hypot(du, dv), 1e-9);
      const double bearing_err = std::abs(hal::wrap_angle(best->bearing_rad - std::atan2(t.left_m, t.ahead_m)));
      worst_bearing = std::max(worst_bearing, bearing_err);
      EXPECT_LT(bearing_err, 1.0 * kDeg);
      // The arms: the field's, turned into the robot's frame, in some order.
      for (const double arm : best->arm_rad) {
        double err = 1e9;
        for (const double field_arm : c.arms_rad) {
          err = std::min(err, std::abs(hal::wrap_angle(arm - (field_arm - robot.theta_rad))));
        }
        worst_arm = std::max(worst_arm, err);
        EXPECT_LT(err, 5.0 * kDeg) << c.id;
      }
    }
    // Nothing else is taken for an L near line C: every corner found within 4 m is one of
    // the field's L junctions (line C's, the penalty area's, the field's), not a T of the
    // goal line or a goal post's foot.
    for (std::size_t i = 0; i < out.corner_count; ++i) {
      const auto& o = out.corners[i];
      const double c = std::cos(robot.theta_rad), s = std::sin(robot.theta_rad);
      const double x = robot.x_m + c * o.floor_m[0] - s * o.floor_m[1];
      const double y = robot.y_m + s * o.floor_m[0] + c * o.floor_m[1];
      const double l_junctions[][2] = {{8.25, 1.5}, {8.25, -1.5}, {6.75, 3.25}, {6.75, -3.25}, {9.0, 6.0}, {9.0, -6.0}};
      double nearest = 1e9;
      for (const auto& j : l_junctions) nearest = std::min(nearest, std::hypot(x - j[0], y - j[1]));
      EXPECT_LT(nearest, 0.1) << "an L at (" << x << ", " << y << ") seen from (" << robot.x_m << ", " << robot.y_m
                              << ", " << robot.theta_rad << ")";
    }
  }
  EXPECT_EQ(found, expected);
  std::printf("omni L corners: %d of %d found, worst %.2f px, bearing %.3f deg, arm %.2f deg\n", found, expected,
              worst_px, worst_bearing / kDeg, worst_arm / kDeg);
}

// The sim-ersow board's calibration (boards/calibration/sim-ersow-omni.csv), made the way the
// paper's Table II was: the robot stood at known distances from an L corner, every 20 cm from
// 0.4 to 2.6 m, and the corner's pixel radius read, here by this stage on rendered frames (4
// directions from the corner, the robot turned a different way at each). A sample is kept
// when the stage finds the corner (within 10 cm on the floor: the robot knows which one it
// stands at). The file must be what the stage measures now: after a change to the stage,
// write it again with TOUCHLINE_WRITE_ERSOW_CALIBRATION=FILE and refit it
// (`touchline calibrate omni`, docs/boards.md).
std::vector<vision::RadialSample> calibration_samples() {
  auto stage = make_stage();
  const std::array<double, 2> corner{8.25, 1.5};  // L+x+y
  std::vector<vision::RadialSample> out;
  std::uint64_t seed = 100;
  for (const double direction_deg : {180.0, 200.0, 225.0, 250.0}) {
    for (int step = 0; step <= 11; ++step) {
      const double d = 0.4 + 0.2 * step;
      const double a = direction_deg * kDeg;
      const hal::Pose2 robot{corner[0] + d * std::cos(a), corner[1] + d * std::sin(a), 0.37 * step + direction_deg * kDeg};
      const Frame f = render(robot, ++seed);
      vision::OmniPercepts p;
      stage.process(f.view(), p);
      const Truth t = truth(robot, corner);
      for (std::size_t i = 0; i < p.corner_count; ++i) {
        if (std::hypot(p.corners[i].floor_m[0] - t.ahead_m, p.corners[i].floor_m[1] - t.left_m) > 0.1) continue;
        out.push_back({p.corners[i].radius_px, d});
        break;
      }
    }
  }
  return out;
}

TEST(OmniLCorners, TheBoardsCalibrationSamplesAreWhatTheStageMeasures) {
  const auto samples = calibration_samples();
  const std::string file = TOUCHLINE_SOURCE_DIR "/boards/calibration/sim-ersow-omni.csv";
  if (const char* write = std::getenv("TOUCHLINE_WRITE_ERSOW_CALIBRATION")) {
    std::ofstream out(write);
    out.precision(10);
    out << "radius_px,distance_m\n# The sim-ersow omni camera's L corner L+x+y from 0.4 to 2.6 m, 4 directions, through\n"
           "# the omni L-corner stage on rendered frames: tests/vision/omni_l_corners_test.cpp\n";
    for (const auto& s : samples) out << s.radius_px << ',' << s.distance_m << '\n';
  }
  const auto stored = vision::read_radial_samples(file);
  ASSERT_EQ(stored.size(), samples.size()) << file << " is out of date";
  for (std::size_t i = 0; i < samples.size(); ++i) {
    EXPECT_NEAR(stored[i].radius_px, samples[i].radius_px, 1e-6) << file << " sample " << i + 1;
    EXPECT_DOUBLE_EQ(stored[i].distance_m, samples[i].distance_m);
  }
  EXPECT_GE(samples.size(), 40u);  // of 48: the stage finds the corner nearly everywhere
}

TEST(OmniLCorners, AFrameOfAnotherSizeIsCountedNotRead) {
  auto stage = make_stage();
  const Frame f = render({7.5, 0.0, 0.0}, 1);
  hal::FrameView v = f.view();
  v.width = 320;
  vision::OmniPercepts out;
  out.corner_count = 3;
  stage.process(v, out);
  EXPECT_FALSE(out.processed);
  EXPECT_EQ(out.corner_count, 0u);
  EXPECT_EQ(stage.unreadable_frames(), 1u);
  EXPECT_EQ(stage.frames(), 1u);
}

TEST(OmniLCorners, ProcessingAFrameAllocatesNothing) {
  auto stage = make_stage();
  const Frame a = render({7.5, 0.2, 0.3}, 1), b = render({7.2, -0.4, -2.0}, 2);
  vision::OmniPercepts out;
  stage.process(a.view(), out);  // warm
  const auto before = touchline::testing::heap_allocations();
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 4; ++i) stage.process((i % 2 ? a : b).view(), out);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / 4.0;
  EXPECT_EQ(touchline::testing::heap_allocations(), before);
  std::printf("omni L-corner stage: %.1f ms a frame\n", ms);
  EXPECT_GE(out.corner_count, 2u);
}

}  // namespace
