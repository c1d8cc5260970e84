// The frame pipeline that the robot's camera task runs: on rendered frames with their
// ground truth, the ball's and goal corners' bearings and distances from the robot's
// centre, the poles of the AVBSLS field through the board's own colour table, the head's
// angles taken at the capture time, and frames it must refuse.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "heap_counter.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/vision_config.hpp"
#include "touchline/vision/frame_pipeline.hpp"
#include "vision_frames.hpp"

using touchline::testing::yuyv_view;

namespace vision = touchline::vision;
namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
namespace boards = touchline::boards;
namespace tt = touchline::testing;

namespace {

using tt::cls;

constexpr double kHeight = 0.12;  // tt::render_frame's camera, mounted at the robot's centre
constexpr double kTilt = -0.2;

// The Ball Blaster field's pipeline on tt::renderer()'s camera, with the trained table.
vision::FramePipelineConfig ballblaster_config() {
  vision::FramePipelineConfig c;
  c.camera = tt::renderer().intrinsics();
  c.camera_height_m = kHeight;
  c.grass = cls("green");
  c.wall = cls("white");
  c.ball = cls("orange");
  c.goals = {{0, cls("blue")}, {1, cls("yellow")}};
  return c;
}

// The true bearing and distance of a floor point from the robot's centre.
struct RangeBearing {
  double bearing, distance;
};
RangeBearing truth(const hal::Pose2& robot, double x, double y) {
  const double dx = x - robot.x_m, dy = y - robot.y_m;
  return {hal::wrap_angle(std::atan2(dy, dx) - robot.theta_rad), std::hypot(dx, dy)};
}

}  // namespace

TEST(FramePipeline, FindsTheBallWithItsBearingAndDistanceFromTheRobot) {
  vision::FramePipeline pipeline(tt::trained_table(), ballblaster_config());
  int views = 0;
  double worst_bearing = 0.0, worst_distance = 0.0;
  std::uint64_t seq = 100;
  for (double d : {0.3, 0.5, 0.7})
    for (double b : {-15.0, 0.0, 12.0})
      for (double pan : {-20.0, 0.0, 25.0}) {
        tt::Shot s;
        s.robot = {-0.5, 0.0, tt::deg(4.0)};  // every ball inside the walls
        s.pan = tt::deg(pan);
        s.tilt = kTilt;
        const double a = s.robot.theta_rad + s.pan + tt::deg(b);
        s.ball = {s.robot.x_m + d * std::cos(a), s.robot.y_m + d * std::sin(a)};
        auto f = tt::render_frame(tt::renderer(), s, 2.0, seq);
        f.encode();
        const auto t = hal::Timestamp{} + std::chrono::milliseconds(50 * seq);
        vision::Percepts p;
        const auto before = tt::heap_allocations();
        pipeline.process(yuyv_view(f.yuyv, f.width, f.height, seq, t), vision::HeadAngles{s.pan, s.tilt}, p);
        EXPECT_EQ(tt::heap_allocations(), before) << "process() allocated";
        EXPECT_EQ(p.outcome, vision::FrameOutcome::processed);
        EXPECT_EQ(p.sequence, seq);
        EXPECT_EQ(p.capture_time, t);
        ++seq;
        ++views;
        ASSERT_TRUE(p.ball.seen && p.ball.on_floor) << d << " m at " << b << " deg, pan " << pan;
        const auto want = truth(s.robot, s.ball[0], s.ball[1]);
        worst_bearing = std::max(worst_bearing, std::abs(hal::wrap_angle(p.ball.bearing_rad - want.bearing)));
        worst_distance = std::max(worst_distance, std::abs(p.ball.distance_m - want.distance) / want.distance);
        EXPECT_NEAR(p.ball.x_m, want.distance * std::cos(want.bearing), 0.03);
      }
  EXPECT_EQ(views, 27);
  std::printf("pipeline ball: 27 views, worst bearing %.2f deg, distance %.1f %%\n", hal::rad_to_deg(worst_bearing),
              100.0 * worst_distance);
  EXPECT_LT(hal::rad_to_deg(worst_bearing), 0.5);
  EXPECT_LT(worst_distance, 0.02);
  EXPECT_EQ(pipeline.counters().ball_seen, 27U);
}

TEST(FramePipeline, GivesTheGoalsMouthCornersOnTheFloor) {
  vision::FramePipeline pipeline(tt::trained_table(), ballblaster_config());
  int corners = 0;
  double worst_b = 0.0, worst_d = 0.0;
  for (double y : {-0.15, 0.0, 0.15}) {
    tt::Shot s;
    s.robot = {0.0, y, tt::deg(180.0)};  // facing the blue goal from the centre line
    s.tilt = kTilt;
    s.ball_visible = false;
    auto f = tt::render_frame(tt::renderer(), s, 2.0, 7);
    f.encode();
    vision::Percepts p;
    pipeline.process(yuyv_view(f.yuyv, f.width, f.height, 1, {}), vision::HeadAngles{0.0, kTilt}, p);
    ASSERT_EQ(p.goal_count, 1) << "only the blue goal is in view";
    const auto& g = p.goals[0];
    EXPECT_EQ(g.field_index, 0);
    EXPECT_NEAR(g.bearing_rad, truth(s.robot, -0.915, 0.0).bearing, tt::deg(3.0));
    EXPECT_FALSE(p.ball.seen);
    // Facing -x, the image's left is the field's -y.
    for (const auto& [c, wy] : {std::pair{g.left, -0.25}, std::pair{g.right, 0.25}}) {
      ASSERT_TRUE(c.seen && c.on_floor) << "from y " << y;
      const auto want = truth(s.robot, -0.915, wy);
      EXPECT_NEAR(c.bearing_rad, want.bearing, tt::deg(1.5)) << "corner at y " << wy << " from " << y;
      EXPECT_NEAR(c.distance_m, want.distance, 0.04 * want.distance) << "corner at y " << wy << " from " << y;
      worst_b = std::max(worst_b, std::abs(c.bearing_rad - want.bearing));
      worst_d = std::max(worst_d, std::abs(c.distance_m - want.distance) / want.distance);
      ++corners;
    }
  }
  EXPECT_EQ(corners, 6);
  std::printf("pipeline goal corners: 6 of 6, worst bearing %.2f deg, distance %.1f %%\n", hal::rad_to_deg(worst_b),
              100.0 * worst_d);
}

// Item 6 of issue #8: a head sweeping at 120 deg/s turns 2.4 degrees in the 20 ms between
// two head reads. The frame was exposed between two reads; its bearing must use the angles
// at the exposure, interpolated, not the newest.
TEST(FramePipeline, TakesTheHeadsAnglesAtTheCaptureTimeNotTheLatest) {
  vision::FramePipeline pipeline(tt::trained_table(), ballblaster_config());
  const double speed = tt::deg(120.0);
  const auto t0 = hal::Timestamp{} + std::chrono::seconds(1);
  vision::HeadHistory history;
  for (int i = 0; i <= 10; ++i) {
    hal::PanTiltState st;
    st.stamp = t0 + std::chrono::milliseconds(20 * i);
    st.pan_rad = tt::deg(-30.0) + speed * 0.02 * i;
    st.tilt_rad = kTilt;
    history.record(st);
  }
  // The frame: exposed at 130 ms, between the reads at 120 and 140 ms; the newest read is at 200 ms.
  const auto capture = t0 + std::chrono::milliseconds(130);
  const double pan_at_capture = tt::deg(-30.0) + speed * 0.13;
  tt::Shot s;
  s.robot = {-0.4, 0.0, 0.0};
  s.pan = pan_at_capture;
  s.tilt = kTilt;
  s.ball = {s.robot.x_m + 0.5 * std::cos(pan_at_capture + 0.05), 0.5 * std::sin(pan_at_capture + 0.05)};
  auto f = tt::render_frame(tt::renderer(), s, 2.0, 3);
  f.encode();
  const auto frame = yuyv_view(f.yuyv, f.width, f.height, 9, capture);
  const double want = truth(s.robot, s.ball[0], s.ball[1]).bearing;

  vision::Percepts p;
  pipeline.process(frame, &history, p);
  ASSERT_EQ(p.outcome, vision::FrameOutcome::processed);
  EXPECT_NEAR(p.head.pan_rad, pan_at_capture, 1e-9);
  ASSERT_TRUE(p.ball.seen);
  EXPECT_LT(std::abs(hal::wrap_angle(p.ball.bearing_rad - want)), tt::deg(0.5));

  // With the newest angles instead, the bearing is off by what the head turned since.
  vision::Percepts latest;
  pipeline.process(frame, vision::HeadAngles{tt::deg(-30.0) + speed * 0.2, kTilt}, latest);
  ASSERT_TRUE(latest.ball.seen);
  EXPECT_GT(std::abs(hal::wrap_angle(latest.ball.bearing_rad - want)), tt::deg(7.0));

  // A frame older than the history, or too far past it: no angles, no percepts, counted.
  vision::Percepts old;
  pipeline.process(yuyv_view(f.yuyv, f.width, f.height, 10, t0 - std::chrono::milliseconds(5)), &history, old);
  EXPECT_EQ(old.outcome, vision::FrameOutcome::no_head_angles);
  EXPECT_FALSE(old.ball.seen);
  EXPECT_EQ(old.sequence, 10U);
  pipeline.process(yuyv_view(f.yuyv, f.width, f.height, 11, t0 + std::chrono::milliseconds(300)), &history, old);
  EXPECT_EQ(old.outcome, vision::FrameOutcome::no_head_angles);
  EXPECT_EQ(pipeline.counters().no_head_angles, 2U);
  EXPECT_EQ(pipeline.counters().processed, 2U);
}

TEST(FramePipeline, RefusesAFrameOfAnotherFormatOrSize) {
  vision::FramePipeline pipeline(tt::trained_table(), ballblaster_config());
  std::vector<std::uint8_t> bytes(320 * 240 * 2, 128);
  vision::Percepts p;
  auto frame = yuyv_view(bytes, 320, 240, 1, {});
  frame.pixel_format = hal::PixelFormat::grey;
  pipeline.process(frame, vision::HeadAngles{}, p);
  EXPECT_EQ(p.outcome, vision::FrameOutcome::wrong_format);
  frame = yuyv_view(bytes, 160, 120, 2, {});
  pipeline.process(frame, vision::HeadAngles{}, p);
  EXPECT_EQ(p.outcome, vision::FrameOutcome::wrong_format);
  frame = yuyv_view(bytes, 320, 240, 3, {});
  frame.data = frame.data.first(1000);  // cut short
  pipeline.process(frame, vision::HeadAngles{}, p);
  EXPECT_EQ(p.outcome, vision::FrameOutcome::wrong_format);
  EXPECT_EQ(pipeline.counters().wrong_format, 3U);
  EXPECT_EQ(pipeline.counters().processed, 0U);

  auto bad = ballblaster_config();
  bad.camera.fx = 0.0;
  EXPECT_THROW(vision::FramePipeline(tt::trained_table(), bad), std::invalid_argument);
  bad = ballblaster_config();
  bad.filter_min_same = 10;
  EXPECT_THROW(vision::FramePipeline(tt::trained_table(), bad), std::invalid_argument);
}

// The sim-avbsls board's own pipeline (its [vision] H,S boxes, its camera's lens and
// mount) on frames of the kid-size field: both poles, complete, at their bearings.
TEST(FramePipeline, TheAvbslsBoardsPipelineFindsBothPolesThroughItsColourTable) {
  const auto board = boards::load_board(std::string(TOUCHLINE_SOURCE_DIR) + "/boards/sim-avbsls.toml");
  const auto config = boards::vision_pipeline_config(board, "head_camera");
  ASSERT_EQ(config.poles.size(), 2U);
  EXPECT_FALSE(config.floor_rules) << "the floor rules would eat the poles' feet";
  vision::FramePipeline pipeline(boards::vision_table(board), config);
  const mocks::SceneRenderer renderer(board.field.model, config.camera);
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(config.camera.width) * config.camera.height * 3);
  std::vector<std::uint8_t> yuyv(static_cast<std::size_t>(config.camera.width) * config.camera.height * 2);
  mocks::SceneBall no_ball;
  no_ball.visible = false;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 2.0);  // the sim camera's sensor noise
  int seen = 0;
  double worst = 0.0;
  for (const auto& [x, y] : {std::pair{-1.5, 0.8}, std::pair{1.0, 1.0}, std::pair{-0.8, -1.0}, std::pair{0.6, -0.9}}) {
    for (std::size_t i = 0; i < board.field.model.poles.size(); ++i) {
      const auto& pole = board.field.model.poles[i];
      // Turned so the pole is 8 degrees left of the heading, the head level and straight.
      const double to_pole = std::atan2(pole.position[1] - y, pole.position[0] - x);
      const hal::Pose2 robot{x, y, to_pole - tt::deg(8.0)};
      renderer.render(mocks::camera_pose(robot, {config.camera_forward_m, config.camera_height_m}, 0.0, 0.0), no_ball,
                      rgb);
      for (auto& b : rgb) b = static_cast<std::uint8_t>(std::clamp(std::lround(b + noise(rng)), 0L, 255L));
      vision::encode_yuyv(rgb, config.camera.width, config.camera.height, yuyv);
      vision::Percepts p;
      pipeline.process(yuyv_view(yuyv, config.camera.width, config.camera.height, 1, {}), vision::HeadAngles{}, p);
      const vision::PoleSighting* found = nullptr;
      for (std::size_t k = 0; k < p.pole_count; ++k)
        if (p.poles[k].field_index == i) found = &p.poles[k];
      ASSERT_NE(found, nullptr) << "pole " << pole.id << " from " << x << ", " << y;
      EXPECT_TRUE(found->observation.complete);
      EXPECT_GT(found->observation.luma_sides, 0) << "the pipeline hands the detector the frame's luma";
      // From the camera (mount_forward_m ahead of the centre) to the pole.
      const double cx = x + config.camera_forward_m * std::cos(robot.theta_rad);
      const double cy = y + config.camera_forward_m * std::sin(robot.theta_rad);
      const double want = hal::wrap_angle(std::atan2(pole.position[1] - cy, pole.position[0] - cx) - robot.theta_rad);
      worst = std::max(worst, std::abs(hal::wrap_angle(found->bearing_rad - want)));
      ++seen;
    }
  }
  EXPECT_EQ(seen, 8);
  std::printf("pipeline poles: 8 of 8 complete, worst bearing %.3f deg\n", hal::rad_to_deg(worst));
  EXPECT_LT(hal::rad_to_deg(worst), 0.3);
}
