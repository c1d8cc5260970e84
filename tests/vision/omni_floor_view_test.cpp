// The omni camera's floor view: the mirror's ring resampled onto a metric grid of the
// floor, classified through the sim-ersow board's colour table, and the classical L-corner
// detector run on it: the ERSOW paper's omnidirectional L corners, on noisy YUYV frames
// of the msl-ersow field through the board's own mirror model.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "field_junctions.hpp"
#include "heap_counter.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/omni_camera.hpp"
#include "touchline/boards/vision_config.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/mocks/scene_renderer.hpp"
#include "touchline/vision/colour_space.hpp"
#include "touchline/vision/l_corner.hpp"
#include "touchline/vision/omni_floor_view.hpp"

namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
namespace field = touchline::field;
namespace vision = touchline::vision;
namespace boards = touchline::boards;
namespace tt = touchline::testing;

namespace {

struct Ersow {
  boards::Board board = boards::load_board(TOUCHLINE_SOURCE_DIR "/boards/sim-ersow.toml");
  boards::OmniCameraModel camera = boards::omni_camera_model(board);
  vision::ColourTable table = boards::vision_table(board);
  field::Field field = [this] {
    field::Field f = board.field.model;
    f.goals.clear();  // MSL goals are white: telling them from lines is not the corner detector's job
    return f;
  }();
};
const Ersow& ersow() {
  static const Ersow e;
  return e;
}

// The omni frame the robot sees at `robot`, with the sim camera's noise, as YUYV.
std::vector<std::uint8_t> omni_frame(const hal::Pose2& robot, std::uint64_t seed) {
  const auto& k = ersow().camera.intrinsics;
  mocks::SceneRenderer renderer(ersow().field, k);
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(k.width) * k.height * 3);
  std::vector<std::uint8_t> yuyv(static_cast<std::size_t>(k.width) * k.height * 2);
  mocks::SceneBall no_ball;
  no_ball.visible = false;
  renderer.render(mocks::omni_camera_pose(robot, {0.0, ersow().camera.viewpoint_height_m}), no_ball, rgb);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 2.0);
  for (auto& b : rgb) b = static_cast<std::uint8_t>(std::clamp(std::lround(b + noise(rng)), 0L, 255L));
  vision::encode_yuyv(rgb, k.width, k.height, yuyv);
  return yuyv;
}

// A field point in the robot's frame.
std::array<double, 2> in_robot(const hal::Pose2& robot, const field::Point2& p) {
  const double dx = p[0] - robot.x_m, dy = p[1] - robot.y_m;
  const double c = std::cos(robot.theta_rad), s = std::sin(robot.theta_rad);
  return {c * dx + s * dy, -s * dx + c * dy};
}

}  // namespace

TEST(OmniFloorView, AFloorPointsCellLooksAtThePixelTheRendererDrawsItAt) {
  const auto& cam = ersow().camera;
  const vision::OmniFloorView view(cam.intrinsics, cam.viewpoint_height_m, {200, 0.03});
  EXPECT_GT(view.visible_cells(), 20000u);
  const hal::Pose2 robot{1.0, -2.0, 0.7};
  const auto pose = mocks::omni_camera_pose(robot, {0.0, cam.viewpoint_height_m});
  for (const auto& [x, y] : {std::pair{1.0, 0.0}, std::pair{0.0, 1.5}, std::pair{-2.0, -0.5}, std::pair{2.2, 2.0}}) {
    const auto px = view.image_pixel(x, y);
    ASSERT_TRUE(px) << x << ", " << y;
    const double c = std::cos(robot.theta_rad), s = std::sin(robot.theta_rad);
    const hal::Vec3 world{robot.x_m + c * x - s * y, robot.y_m + s * x + c * y, 0.0};
    const auto drawn = hal::project(cam.intrinsics, mocks::to_camera_frame(pose, world));
    ASSERT_TRUE(drawn);
    EXPECT_NEAR((*px)[0], (*drawn)[0], 1e-9);
    EXPECT_NEAR((*px)[1], (*drawn)[1], 1e-9);
    // The grid's geometry: a floor point's cell gives the point back.
    const auto g = view.grid_position(x, y);
    ASSERT_TRUE(g);
    const auto back = view.floor_point((*g)[0], (*g)[1]);
    EXPECT_NEAR(back[0], x, 1e-12);
    EXPECT_NEAR(back[1], y, 1e-12);
  }
  EXPECT_FALSE(view.grid_position(10.0, 0.0));
  EXPECT_FALSE(view.image_pixel(0.0, 0.0)) << "straight down is the camera's own reflection";
  EXPECT_THROW(vision::OmniFloorView(cam.intrinsics, 0.0), std::invalid_argument);
  EXPECT_THROW(vision::OmniFloorView(cam.intrinsics, 0.6, {0, 0.02}), std::invalid_argument);
}

TEST(OmniFloorView, TheGoalAreasLCornersFoundOnTheFloorWithinThreeImagePixels) {
  const auto& cam = ersow().camera;
  const vision::OmniFloorView view(cam.intrinsics, cam.viewpoint_height_m, {300, 0.02});
  vision::ClassImage floor(view.cells(), view.cells());
  // On the floor view a line 0.125 m wide is 6 cells; nearer the grid's edge than 0.4 m a T
  // whose bar leaves the grid would look like an L.
  vision::LCornerDetector detector(view.cells(), view.cells(), {});
  const auto white = vision::colour_class_named("white").value();
  struct Case {
    hal::Pose2 robot;
  };
  // Around the east goal area's corners (8.25, +-1.5) and the penalty area's, turned every way.
  const Case cases[] = {{{7.2, 0.6, 0.0}}, {{7.4, -0.4, 1.2}}, {{7.0, 2.4, -2.0}}, {{7.6, -2.5, 2.6}}, {{7.1, 1.0, -0.7}}};
  int corners = 0;
  double worst_m = 0.0, worst_px = 0.0;
  std::uint64_t seed = 3;
  for (const auto& c : cases) {
    const auto yuyv = omni_frame(c.robot, seed++);
    const vision::YuyvView frame(yuyv.data(), cam.intrinsics.width, cam.intrinsics.height,
                                 static_cast<std::size_t>(cam.intrinsics.width) * 2);
    const auto before = tt::heap_allocations();
    ASSERT_TRUE(view.classify(frame, ersow().table, floor));
    EXPECT_EQ(tt::heap_allocations(), before);
    std::array<vision::LCorner, 16> out;
    const std::size_t n = detector.find(floor, white, out);
    // The L corners within 2 m and clear of the grid's border: each found, at its place.
    std::vector<std::array<double, 2>> truths;
    for (const auto& j : tt::l_junctions(ersow().field)) {
      const auto p = in_robot(c.robot, {j[0], j[1]});
      const auto g = view.grid_position(p[0], p[1]);
      if (std::hypot(p[0], p[1]) > 2.0 || !g || (*g)[0] < 25 || (*g)[1] < 25 || (*g)[0] > 275 || (*g)[1] > 275) continue;
      truths.push_back(p);
    }
    ASSERT_FALSE(truths.empty()) << "the case must see a corner";
    for (const auto& t : truths) {
      ++corners;
      double best = 1e9;
      std::array<double, 2> at{};
      for (std::size_t i = 0; i < n; ++i) {
        const auto p = view.floor_point(out[i].position[0], out[i].position[1]);
        const double d = std::hypot(p[0] - t[0], p[1] - t[1]);
        if (d < best) {
          best = d;
          at = p;
        }
      }
      ASSERT_LT(best, 0.06) << "robot (" << c.robot.x_m << ", " << c.robot.y_m << "): no L at (" << t[0] << ", " << t[1] << ")";
      const auto seen = view.image_pixel(at[0], at[1]);
      const auto truth_px = view.image_pixel(t[0], t[1]);
      ASSERT_TRUE(seen && truth_px);
      worst_m = std::max(worst_m, best);
      worst_px = std::max(worst_px, std::hypot((*seen)[0] - (*truth_px)[0], (*seen)[1] - (*truth_px)[1]));
    }
    // Nothing reported where the field's lines make no L.
    for (std::size_t i = 0; i < n; ++i) {
      const auto p = view.floor_point(out[i].position[0], out[i].position[1]);
      double best = 1e9;
      for (const auto& j : tt::l_junctions(ersow().field)) {
        const auto q = in_robot(c.robot, {j[0], j[1]});
        best = std::min(best, std::hypot(p[0] - q[0], p[1] - q[1]));
      }
      EXPECT_LT(best, 0.1) << "an L at (" << p[0] << ", " << p[1] << ") where the field has none";
    }
  }
  std::printf("omni floor view: %d L corners found, worst %.3f m on the floor, %.2f px in the omni image\n", corners,
              worst_m, worst_px);
  EXPECT_GE(corners, 5);
  EXPECT_LT(worst_px, 3.0);  // the threshold for an L corner, in the camera's own pixels
}
