// The goal's corner features (Ball Blaster 4.5) on rendered frames of the blue goal from
// several places, against where the camera model puts the goal's mouth corners on the floor.

#include <gtest/gtest.h>

#include <cmath>

#include "touchline/vision/adaptive_sampling.hpp"
#include "touchline/vision/class_filter.hpp"
#include "touchline/vision/goal_corners.hpp"
#include "touchline/mocks/scene_renderer.hpp"
#include "vision_frames.hpp"

namespace vision = touchline::vision;
namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
namespace tt = touchline::testing;

namespace {
using touchline::testing::cls;

const vision::ColourTable& table() { return tt::trained_table(); }
}  // namespace

TEST(GoalCorners, FoundWithinThreePixelsOfTheMouthsCornersOnTheFloor) {
  const auto r = tt::renderer();
  const auto& k = r.intrinsics();
  vision::SamplingConfig sc;
  sc.interesting[cls("blue")] = true;
  vision::AdaptiveSampler sampler(k.width, k.height, sc);
  vision::ClassImage sampled(k.width, k.height), clean(k.width, k.height);
  const vision::GoalCornerConfig config{cls("blue"), cls("white"), cls("green"), 60, 2};
  int corners = 0, found = 0;
  double worst = 0.0;
  std::uint64_t seed = 40;
  for (double x : {0.0, 0.3})
    for (double y : {-0.15, 0.0, 0.15})
      for (double tilt : {-0.1, -0.2}) {
        tt::Shot shot;
        shot.robot = {x, y, tt::deg(180.0)};
        shot.tilt = tilt;
        shot.ball_visible = false;
        auto f = tt::render_frame(r, shot, 2.0, seed++);
        f.encode();
        const vision::YuyvView view(f.yuyv.data(), f.width, f.height, static_cast<std::size_t>(f.width) * 2);
        sampler.run(table(), view, sampled);
        vision::filter_same_class(sampled, clean, sc.interesting, 4, sampler.whole_blocks());
        const auto g = vision::find_goal_corners(clean, table(), view, config, vision::horizon_row(k, tilt));
        const auto pose = mocks::camera_pose(shot.robot, {0.0, 0.12}, 0.0, tilt);
        // Facing -x, the image's left is the field's -y.
        for (const auto& [corner, wy] : {std::pair{g.left, -0.25}, std::pair{g.right, 0.25}}) {
          const auto truth = hal::project(k, mocks::to_camera_frame(pose, {-0.915, wy, 0.0}));
          ASSERT_TRUE(truth);
          if ((*truth)[0] < 4 || (*truth)[0] > k.width - 5 || (*truth)[1] > k.height - 5) continue;  // out of view
          ++corners;
          if (!corner.found) {
            ADD_FAILURE() << "no corner at y " << wy << " from " << x << ", " << y << " tilt " << tilt;
            continue;
          }
          ++found;
          const double err = std::hypot(corner.u - (*truth)[0], corner.v - (*truth)[1]);
          worst = std::max(worst, err);
          EXPECT_LT(err, 3.0) << "corner y " << wy << " from " << x << ", " << y << " tilt " << tilt << ": (" << corner.u
                              << ", " << corner.v << ") vs (" << (*truth)[0] << ", " << (*truth)[1] << ")";
        }
      }
  EXPECT_GE(corners, 16);
  EXPECT_EQ(found, corners);
  std::printf("goal corners: %d of %d found, worst error %.2f px\n", found, corners, worst);
}

TEST(GoalCorners, NoneWithoutEnoughGoalAndNoneAboveTheHorizon) {
  const auto r = tt::renderer();
  tt::Shot shot;
  shot.robot = {0.0, 0.0, tt::deg(180.0)};
  shot.tilt = -0.1;
  shot.ball_visible = false;
  auto f = tt::render_frame(r, shot, 2.0, 3);
  f.encode();
  const vision::YuyvView view(f.yuyv.data(), f.width, f.height, static_cast<std::size_t>(f.width) * 2);
  vision::ClassImage img(f.width, f.height);
  table().classify(view, img);
  const vision::GoalCornerConfig config{cls("blue"), cls("white"), cls("green"), 60, 2};
  const auto seen = vision::find_goal_corners(img, table(), view, config, 0.0);
  EXPECT_TRUE(seen.left.found);
  EXPECT_TRUE(seen.right.found);
  // The horizon below the corners: they cannot be on the floor.
  const auto above = vision::find_goal_corners(img, table(), view, config, f.height);
  EXPECT_FALSE(above.left.found);
  EXPECT_FALSE(above.right.found);
  // Looking at the yellow goal's colour where there is none.
  const vision::GoalCornerConfig yellow{cls("yellow"), cls("white"), cls("green"), 60, 2};
  EXPECT_EQ(vision::find_goal_corners(img, table(), view, yellow, 0.0).goal_pixels, 0);
  EXPECT_FALSE(vision::find_goal_corners(img, table(), view, yellow, 0.0).left.found);
}

// Another robot (a black cylinder) stands in front of the blue goal's left post: the goal
// and the wall no longer meet there, and the edges found would be the robot's outline.
// That corner is refused as occluded; the other is found where it was.
TEST(GoalCorners, ACornerARobotStandsInFrontOfIsRefusedAsOccluded) {
  const auto base = tt::ballblaster_field();
  const auto k = hal::CameraIntrinsics::from_fov(320, 240, 60.0 * 3.14159265358979323846 / 180.0);
  const vision::GoalCornerConfig config{cls("blue"), cls("white"), cls("green"), 60, 2};
  tt::Shot shot;
  shot.robot = {0.0, 0.0, tt::deg(180.0)};
  shot.tilt = -0.1;
  shot.ball_visible = false;
  const auto corners_with = [&](bool robot) {
    auto f = base;
    if (robot) {
      touchline::field::Pole other;  // on the line from the camera to the post at (-0.915, -0.25)
      other.id = "robot";
      other.position = {-0.6, -0.17};
      other.radius_m = 0.09;
      other.segment_height_m = 0.2;
      other.segments = {touchline::field::Rgb{35, 35, 38}};
      other.segment_names = {"robot"};
      f.poles.push_back(other);
    }
    const mocks::SceneRenderer r(f, k);
    auto frame = tt::render_frame(r, shot, 2.0, 5);
    frame.encode();
    const vision::YuyvView view(frame.yuyv.data(), frame.width, frame.height, static_cast<std::size_t>(frame.width) * 2);
    vision::ClassImage img(frame.width, frame.height);
    table().classify(view, img);
    return vision::find_goal_corners(img, table(), view, config, 0.0);
  };
  const auto clear = corners_with(false);
  const auto hidden = corners_with(true);
  ASSERT_TRUE(clear.left.found);
  ASSERT_TRUE(clear.right.found);
  EXPECT_FALSE(clear.left.occluded);
  EXPECT_FALSE(hidden.left.found);
  EXPECT_TRUE(hidden.left.occluded);
  ASSERT_TRUE(hidden.right.found);
  EXPECT_NEAR(hidden.right.u, clear.right.u, 1.0);
  EXPECT_NEAR(hidden.right.v, clear.right.v, 1.0);
}
