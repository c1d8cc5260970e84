// L-shaped line corners (ERSOW) on rendered frames of the msl-ersow field through the
// sim-ersow board's head camera (320 x 240, 60 degrees, 0.6 m up), tilted down at the goal
// area's corners from several places: each L corner in view found within 3 px (the issue's
// threshold) of its true image position, and nothing reported where there is no L. The true
// L junctions are computed from the field's lines (two lines that share an end at a right
// angle: the goal areas' and penalty areas' corners and the field's own), and the field's
// listed [[corners]] must be among them. The goals are left out of the scene: MSL goals are
// white, and telling a goal's frame from a painted line is the rejection heuristics' job
// (issue #8, item 3), not this detector's.
// The frames get the sim camera's noise and YUYV encoding, and are classified through the
// sim-ersow board's colour table, as on the robot.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <random>

#include "field_junctions.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/vision_config.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/mocks/scene_renderer.hpp"
#include "touchline/vision/colour_class.hpp"
#include "touchline/vision/colour_space.hpp"
#include "touchline/vision/l_corner.hpp"

namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
namespace field = touchline::field;
namespace vision = touchline::vision;

namespace {

const field::Field& ersow() {
  static const field::Field f = [] {
    field::Field g = touchline::boards::load_field(TOUCHLINE_SOURCE_DIR "/boards/fields/msl-ersow.toml");
    g.goals.clear();
    return g;
  }();
  return f;
}

using touchline::testing::l_junctions;

TEST(LCorner, TheListedCornersAreLJunctionsOfTheLines) {
  const auto junctions = l_junctions(ersow());
  EXPECT_EQ(junctions.size(), 4u + 4u + 4u);  // the field's, the penalty areas', the goal areas'
  for (const auto& c : ersow().corners) {
    if (c.kind != "L") continue;
    bool found = false;
    for (const auto& j : junctions) found = found || std::hypot(j[0] - c.position[0], j[1] - c.position[1]) < 1e-6;
    EXPECT_TRUE(found) << c.id;
  }
}

const hal::CameraIntrinsics kHead = hal::CameraIntrinsics::from_fov(320, 240, hal::deg_to_rad(60.0));
const mocks::CameraMount kMount{0.05, 0.6};

// The class per pixel: the frame with the sim camera's noise (2 levels), as YUYV, through
// the sim-ersow board's colour table (its [vision] H,S boxes), as the robot classifies it.
vision::ClassImage classify(std::vector<std::uint8_t> rgb, std::uint64_t seed) {
  static const vision::ColourTable table =
      touchline::boards::vision_table(touchline::boards::load_board(TOUCHLINE_SOURCE_DIR "/boards/sim-ersow.toml"));
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 2.0);
  for (auto& b : rgb) b = static_cast<std::uint8_t>(std::clamp(std::lround(b + noise(rng)), 0L, 255L));
  std::vector<std::uint8_t> yuyv(static_cast<std::size_t>(kHead.width) * kHead.height * 2);
  vision::encode_yuyv(rgb, kHead.width, kHead.height, yuyv);
  vision::ClassImage out(kHead.width, kHead.height);
  table.classify(vision::YuyvView(yuyv.data(), kHead.width, kHead.height, static_cast<std::size_t>(kHead.width) * 2), out);
  return out;
}

struct View {
  std::vector<hal::Pixel> l_corners;  // true image positions of the L corners in view
  std::vector<vision::LCorner> found;
};

View look(const hal::Pose2& robot, double tilt_rad) {
  mocks::SceneRenderer r(ersow(), kHead);
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(kHead.width) * kHead.height * 3);
  mocks::SceneBall no_ball;
  no_ball.visible = false;
  const auto pose = mocks::camera_pose(robot, kMount, 0.0, tilt_rad);
  r.render(pose, no_ball, rgb);
  View view;
  for (const auto& c : l_junctions(ersow())) {
    const hal::Vec3 camera = mocks::to_camera_frame(pose, {c[0], c[1], 0.0});
    // In view, out of the detector's border (20 px) and within 4.5 m (beyond, a 0.125 m line
    // is under 4 px wide here and the detector is not asked to find it).
    if (camera[2] <= 0.1 || std::hypot(camera[0], camera[1], camera[2]) > 4.5) continue;
    const auto px = hal::project(kHead, camera);
    if (px && (*px)[0] >= 20 && (*px)[1] >= 20 && (*px)[0] <= kHead.width - 21 && (*px)[1] <= kHead.height - 21) {
      view.l_corners.push_back(*px);
    }
  }
  vision::LCornerDetector detector(kHead.width, kHead.height, {});
  std::array<vision::LCorner, 16> out;
  // The noise's seed, from the robot's place; through a signed integer, as a negative
  // double converted to an unsigned one is undefined (UBSan found it).
  const auto seed = static_cast<std::uint64_t>(static_cast<std::int64_t>(1000.0 * (robot.x_m + 3.0 * robot.y_m)));
  const std::size_t n = detector.find(classify(rgb, seed), vision::colour_class_named("white").value(), out);
  view.found.assign(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n));
  return view;
}

TEST(LCorner, FindsTheGoalAreasCornersWithinThreePixels) {
  // The east goal area's corners, (8.25, 1.5) and (8.25, -1.5), from 1.5 to 3.5 m, straight
  // on and from the side, with the camera tilted 16 to 30 degrees down; and whatever other L
  // junction is in view. Measured: at most 1.9 px off, most under 0.7 px.
  struct Case {
    hal::Pose2 robot;
    double tilt_deg;
  };
  const Case cases[] = {
      {{6.9, 1.2, 0.2}, -30.0},  {{6.2, 0.8, 0.35}, -22.0}, {{5.5, 1.5, 0.0}, -16.0},
      {{7.0, 2.8, -0.8}, -28.0}, {{6.5, -0.5, 0.8}, -20.0}, {{7.0, -2.6, 0.7}, -25.0},  // the (8.25, -1.5) corner
  };
  int corners = 0;
  double worst = 0.0;
  for (const auto& c : cases) {
    const View v = look(c.robot, hal::deg_to_rad(c.tilt_deg));
    ASSERT_FALSE(v.l_corners.empty()) << "the case must see a corner";
    for (const auto& truth : v.l_corners) {
      ++corners;
      double best = 1e9;
      for (const auto& f : v.found) best = std::min(best, std::hypot(f.position[0] - truth[0], f.position[1] - truth[1]));
      EXPECT_LT(best, 3.0) << "robot (" << c.robot.x_m << ", " << c.robot.y_m << ") corner at (" << truth[0] << ", "
                           << truth[1] << ")";
      worst = std::max(worst, best);
    }
    for (const auto& f : v.found) {
      double best = 1e9;
      for (const auto& truth : v.l_corners) best = std::min(best, std::hypot(f.position[0] - truth[0], f.position[1] - truth[1]));
      EXPECT_LT(best, 3.0) << "robot (" << c.robot.x_m << ", " << c.robot.y_m << "): an L at (" << f.position[0] << ", "
                           << f.position[1] << ") where there is none";
    }
  }
  EXPECT_GE(corners, 6);
  std::printf("L corners: %d in view found, worst %.2f px\n", corners, worst);
}

TEST(LCorner, AStraightLineAndATJunctionAreNoL) {
  // The halfway line meets the touch line at (0, 6) in a T; further in, the halfway line
  // alone is a straight line. Both are in view (checked), no L is within 4.5 m, none is found.
  struct Case {
    hal::Pose2 robot;
    std::array<double, 3> seen;  // a point of the field that must be in view
  };
  const Case cases[] = {{{-1.5, 4.2, 0.6}, {0.0, 6.0, 0.0}}, {{-1.5, 0.0, 0.0}, {0.0, 0.0, 0.0}}};
  for (const auto& c : cases) {
    const auto pose = mocks::camera_pose(c.robot, kMount, 0.0, hal::deg_to_rad(-25.0));
    const auto px = hal::project(kHead, mocks::to_camera_frame(pose, {c.seen[0], c.seen[1], c.seen[2]}));
    ASSERT_TRUE(px && (*px)[0] > 30 && (*px)[0] < kHead.width - 30 && (*px)[1] > 30 && (*px)[1] < kHead.height - 30)
        << "(" << c.seen[0] << ", " << c.seen[1] << ") is not well in view";
    const View v = look(c.robot, hal::deg_to_rad(-25.0));
    EXPECT_TRUE(v.l_corners.empty());
    EXPECT_TRUE(v.found.empty()) << v.found.size() << " found, the first at (" << v.found[0].position[0] << ", "
                                 << v.found[0].position[1] << ")";
  }
}

}  // namespace
