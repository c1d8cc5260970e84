// The Ball Blaster EKF on rendered frames: the report's field drawn by the scene renderer,
// the frame pipeline's goal corners (Ball Blaster 4.5) turned into observations by
// corner_observations (5.2.1), and the filter finding the pose from them. Unlike the
// synthetic tests (localization_ballblaster_test.cpp), the pixels here carry the corner
// extractor's own error, which is neither Gaussian nor independent between frames.

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <span>
#include <vector>

#include "heap_counter.hpp"
#include "touchline/localization/ballblaster_ekf.hpp"
#include "touchline/localization/ballblaster_vision.hpp"
#include "touchline/vision/frame_pipeline.hpp"
#include "vision_frames.hpp"

using touchline::testing::yuyv_view;

namespace hal = touchline::hal;
namespace loc = touchline::localization;
namespace vision = touchline::vision;
namespace tt = touchline::testing;

namespace {

constexpr double kHeight = 0.075;  // the report's camera height
constexpr double kTilt = -0.1;

vision::FramePipelineConfig pipeline_config() {
  vision::FramePipelineConfig c;
  c.camera = tt::renderer().intrinsics();
  c.camera_height_m = kHeight;
  c.grass = tt::cls("green");
  c.wall = tt::cls("white");
  c.ball = tt::cls("orange");
  c.goals = {{0, tt::cls("blue")}, {1, tt::cls("yellow")}};
  return c;
}

Eigen::Vector2d relative(const hal::Pose2& robot, const Eigen::Vector2d& w) {
  const double c = std::cos(robot.theta_rad), s = std::sin(robot.theta_rad);
  const double dx = w(0) - robot.x_m, dy = w(1) - robot.y_m;
  return {dx * c + dy * s, -dx * s + dy * c};
}

}  // namespace

TEST(BallBlasterFrames, CornerVisionFromTheFieldAndThePipeline) {
  const auto f = tt::ballblaster_field();
  const auto v = loc::corner_vision(f, pipeline_config(), 2.0, 0.002);
  EXPECT_EQ(v.colour_of_goal[0], loc::GoalColour::blue);  // the field file lists blue first
  EXPECT_EQ(v.colour_of_goal[1], loc::GoalColour::yellow);
  EXPECT_FALSE(v.colour_of_goal[2]);
  EXPECT_EQ(v.camera.height_m, kHeight);
  auto bad = pipeline_config();
  bad.goals.push_back({5, tt::cls("blue")});
  EXPECT_THROW((void)loc::corner_vision(f, bad, 2.0, 0.002), std::invalid_argument);
  EXPECT_THROW((void)loc::corner_vision(f, pipeline_config(), -1.0, 0.002), std::invalid_argument);
}

// From three places, looking at one goal and then the other: every corner the pipeline finds
// triangulates near the truth, and the filter, started 10 cm and 10 degrees off, ends near
// the true pose.
TEST(BallBlasterFrames, TheFilterFindsThePoseFromRenderedFrames) {
  const auto field = tt::ballblaster_field();
  const auto corners = loc::goal_corners(field);
  const auto cv = loc::corner_vision(field, pipeline_config(), 2.0, 0.002);
  vision::FramePipeline pipeline(tt::trained_table(), pipeline_config());
  const auto renderer = tt::renderer();
  int observations = 0;
  double worst_range = 0.0, worst_bearing = 0.0, worst_xy = 0.0, worst_theta = 0.0;
  std::uint64_t seq = 1;
  for (const hal::Pose2 robot :
       {hal::Pose2{-0.3, 0.1, 0.3}, hal::Pose2{0.2, -0.2, 2.0}, hal::Pose2{0.05, 0.25, -1.2}}) {
    loc::BallBlasterEkf f({}, corners);
    loc::PoseEstimate start;
    start.pose = {robot.x_m + 0.07, robot.y_m - 0.07, robot.theta_rad + 0.17};
    start.covariance = {0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.04};
    ASSERT_EQ(f.reset(start), loc::FilterOutcome::accepted);
    for (int frame = 0; frame < 8; ++frame) {
      const double goal_x = frame % 2 == 0 ? 0.915 : -0.915;
      tt::Shot shot;
      shot.robot = robot;
      shot.pan = hal::wrap_angle(std::atan2(-robot.y_m, goal_x - robot.x_m) - robot.theta_rad);
      shot.tilt = kTilt;
      shot.ball_visible = false;
      auto img = tt::render_frame(renderer, shot, 2.0, seq, kHeight);
      img.encode();
      const auto t = hal::Timestamp{} + std::chrono::milliseconds(50 * seq);
      vision::Percepts p;
      pipeline.process(yuyv_view(img.yuyv, img.width, img.height, seq++, t), vision::HeadAngles{shot.pan, shot.tilt}, p);
      std::array<loc::CornerObservation, 8> obs{};
      const auto before = tt::heap_allocations();
      const std::size_t n = loc::corner_observations(cv, p, obs);
      for (std::size_t i = 0; i < n; ++i) (void)f.update(obs[i]);
      EXPECT_EQ(tt::heap_allocations(), before);
      EXPECT_EQ(n, 2u) << "both corners of the goal at x " << goal_x << " from " << robot.x_m << ", " << robot.y_m;
      for (std::size_t i = 0; i < n; ++i) {
        const auto& o = obs[i];
        ASSERT_TRUE(o.colour && o.side);
        EXPECT_EQ(o.stamp, t);
        EXPECT_EQ(*o.colour, goal_x > 0 ? loc::GoalColour::yellow : loc::GoalColour::blue);
        const auto& c =
            corners[(*o.colour == loc::GoalColour::yellow ? 0 : 2) + (*o.side == loc::GoalSide::left ? 0 : 1)];
        const Eigen::Vector2d truth = relative(robot, c.position);
        worst_range = std::max(worst_range, std::abs(o.position.norm() - truth.norm()) / truth.norm());
        worst_bearing = std::max(worst_bearing, std::abs(hal::wrap_angle(std::atan2(o.position(1), o.position(0)) -
                                                                         std::atan2(truth(1), truth(0)))));
        ++observations;
      }
    }
    const double exy = std::hypot(f.state()(0) - robot.x_m, f.state()(1) - robot.y_m);
    const double eth = std::abs(hal::wrap_angle(f.state()(2) - robot.theta_rad));
    worst_xy = std::max(worst_xy, exy);
    worst_theta = std::max(worst_theta, eth);
    EXPECT_GE(f.counters().accepted, 12u);
    EXPECT_EQ(f.counters().gated, 0u);
  }
  std::printf(
      "rendered frames: %d corners, worst range error %.1f %%, bearing %.2f deg; worst pose error %.1f mm, "
      "%.2f deg\n",
      observations, 100 * worst_range, worst_bearing * 180 / 3.14159265358979, worst_xy * 1000,
      worst_theta * 180 / 3.14159265358979);
  EXPECT_EQ(observations, 48);
  EXPECT_LT(worst_range, 0.04);    // measured 2.2 %
  EXPECT_LT(worst_bearing, 0.01);  // 0.29 degrees
  EXPECT_LT(worst_xy, 0.02);       // 6.9 mm
  EXPECT_LT(worst_theta, 0.01);    // 0.09 degrees
}
