// The robot's localization task (method "fused"): odometry steps, compass and goal
// corners into the fusing filter; and the error statistics the run summary reports.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "heap_counter.hpp"
#include "touchline/localization/error_statistics.hpp"
#include "touchline/localization/geometry.hpp"
#include "touchline/localization/robot_localizer.hpp"

namespace hal = touchline::hal;
namespace loc = touchline::localization;
namespace field = touchline::field;
namespace vision = touchline::vision;

namespace {

hal::Timestamp ms(std::int64_t t) { return hal::Timestamp::from_ns(t * 1'000'000); }

// A goal at each end of a 3 m field, as the Ball Blaster field has them.
field::Field two_goals() {
  field::Field f;
  f.length_m = 3.0;
  f.width_m = 2.0;
  field::Goal blue;
  blue.name = "blue";
  blue.center = {-1.5, 0.0};
  blue.facing_rad = 0.0;
  blue.width_m = 0.6;
  field::Goal yellow = blue;
  yellow.name = "yellow";
  yellow.center = {1.5, 0.0};
  yellow.facing_rad = std::numbers::pi;
  f.goals = {blue, yellow};
  return f;
}

loc::RobotLocalizerConfig config(const hal::Pose2& start, double sd_xy = 0.2, double sd_theta = 0.2) {
  loc::RobotLocalizerConfig c;
  c.start.pose = start;
  c.start.covariance = {sd_xy * sd_xy, 0, 0, 0, sd_xy * sd_xy, 0, 0, 0, sd_theta * sd_theta};
  return c;
}

// Exact range and bearing of a field point from `pose`, as the pipeline reports it.
vision::FloorPointSighting sighting(const hal::Pose2& pose, const field::Point2& at) {
  const double c = std::cos(pose.theta_rad), s = std::sin(pose.theta_rad);
  const double dx = at[0] - pose.x_m, dy = at[1] - pose.y_m;
  const double x = c * dx + s * dy, y = -s * dx + c * dy;
  vision::FloorPointSighting p;
  p.seen = true;
  p.on_floor = true;
  p.bearing_rad = std::atan2(y, x);
  p.distance_m = std::hypot(x, y);
  return p;
}

vision::Percepts frame(std::uint64_t sequence, hal::Timestamp t, const hal::Pose2& pose, const field::Field& f,
                       std::size_t goal) {
  vision::Percepts p;
  p.sequence = sequence;
  p.capture_time = t;
  p.outcome = vision::FrameOutcome::processed;
  p.goal_count = 1;
  p.goals[0].field_index = static_cast<std::uint8_t>(goal);
  const auto mouth = field::goal_mouth(f.goals[goal]);
  p.goals[0].left = sighting(pose, mouth.left);
  p.goals[0].right = sighting(pose, mouth.right);
  return p;
}

// Straight ahead at 0.2 m/s along +x from (-0.5, 0.3), in 5 ms increments with little noise.
struct Drive {
  hal::Pose2 truth{-0.5, 0.3, 0.0};
  loc::OdometrySteps steps{std::chrono::milliseconds(20)};
  std::int64_t t_ms = 0;
  Drive() {
    loc::OdometryIncrement latch;
    latch.stamp = ms(0);
    steps.add(latch);
  }
  void advance(int increments) {
    for (int i = 0; i < increments; ++i) {
      t_ms += 5;
      loc::OdometryIncrement u;
      u.stamp = ms(t_ms);
      u.dx_m = 0.001;
      u.covariance = {1e-8, 0, 0, 0, 1e-8, 0, 0, 0, 1e-8};
      steps.add(u);
      truth.x_m += 0.001;
    }
  }
};

}  // namespace

TEST(GoalMouth, LeftAndRightAsSeenFromTheField) {
  const auto f = two_goals();
  // From the middle, facing the yellow goal (+x): its left post is at +y.
  const auto yellow = field::goal_mouth(f.goals[1]);
  EXPECT_NEAR(yellow.left[0], 1.5, 1e-12);
  EXPECT_NEAR(yellow.left[1], 0.3, 1e-12);
  EXPECT_NEAR(yellow.right[1], -0.3, 1e-12);
  // Facing the blue goal (-x): its left post is at -y.
  const auto blue = field::goal_mouth(f.goals[0]);
  EXPECT_NEAR(blue.left[0], -1.5, 1e-12);
  EXPECT_NEAR(blue.left[1], -0.3, 1e-12);
  EXPECT_NEAR(blue.right[1], 0.3, 1e-12);
}

TEST(RobotLocalizer, ExactGoalCornersCorrectAWrongStart) {
  const auto f = two_goals();
  Drive d;
  // The start is 11 cm and 8 degrees off; exact corners put it right. (Told they are
  // exact, an EKF that far off would jump on its first, badly linearised update and
  // then gate the rest: the filter is told 1% and 0.3 degrees.)
  auto cfg = config({d.truth.x_m + 0.05, d.truth.y_m - 0.1, 0.14});
  cfg.corner_range_rel_std = 0.01;
  cfg.corner_range_min_std_m = 0.0;
  cfg.corner_bearing_std_rad = hal::deg_to_rad(0.3);
  loc::RobotLocalizer l(cfg, f);
  EXPECT_FALSE(l.started());
  for (std::uint64_t k = 1; k <= 40; ++k) {
    d.advance(8);  // 40 ms
    l.add_odometry(d.steps);
    // The frame was exposed 20 ms ago, at a step's end: the filter applies it there, in
    // its history. (A capture time inside a step is applied at that step's start.)
    hal::Pose2 then = d.truth;
    then.x_m -= 0.004;
    l.add_percepts(frame(k, ms(d.t_ms - 20), then, f, 1));
  }
  ASSERT_TRUE(l.started());
  // The estimate is at the newest step's end: the truth at that time.
  EXPECT_EQ(l.stamp(), ms(d.t_ms));
  EXPECT_NEAR(l.estimate().pose.x_m, d.truth.x_m, 1e-3);
  EXPECT_NEAR(l.estimate().pose.y_m, d.truth.y_m, 1e-3);
  EXPECT_NEAR(l.estimate().pose.theta_rad, d.truth.theta_rad, hal::deg_to_rad(0.1));
  const auto& c = l.counters();
  EXPECT_EQ(c.goal_corners.offered, 80u);
  EXPECT_EQ(c.goal_corners.accepted, 80u);
  EXPECT_EQ(c.frames, 40u);
  EXPECT_EQ(c.frames_missed, 0u);
  EXPECT_EQ(c.odometry_steps, 80u);
  EXPECT_EQ(c.odometry_steps_lost, 0u);
  EXPECT_GT(l.filter()->counters().late, 0u);
}

TEST(RobotLocalizer, TheCompassIsTurnedIntoTheFieldFrameByItsOffset) {
  const auto f = two_goals();
  Drive d;
  auto cfg = config(d.truth, 0.01, 0.3);
  cfg.compass_offset_rad = hal::deg_to_rad(30.0);  // the compass reads 30 degrees facing +x
  loc::RobotLocalizer l(cfg, f);
  for (int k = 1; k <= 20; ++k) {
    d.advance(4);
    l.add_odometry(d.steps);
    hal::CompassSample s;
    s.stamp = ms(d.t_ms);
    s.heading_rad = hal::deg_to_rad(30.0);
    s.variance_rad2 = 1e-4;
    l.add_compass(s);
    l.add_compass(s);  // the same sample again: ignored
  }
  EXPECT_NEAR(l.estimate().pose.theta_rad, 0.0, 1e-3);
  EXPECT_EQ(l.counters().compass.offered, 20u);
  EXPECT_EQ(l.counters().compass.accepted, 20u);
}

TEST(RobotLocalizer, TheCompassFloorWidensASensorThatClaimsTooMuch) {
  const auto f = two_goals();
  Drive d;
  auto cfg = config(d.truth, 0.01, 0.3);
  cfg.compass_min_std_rad = 0.1;
  loc::RobotLocalizer l(cfg, f);
  d.advance(4);
  l.add_odometry(d.steps);
  const double before = l.filter()->covariance()(2, 2);
  hal::CompassSample s;
  s.stamp = ms(d.t_ms);
  s.variance_rad2 = 1e-8;  // claims 0.006 degrees
  l.add_compass(s);
  // One update with variance 0.01 on a prior of 0.09: the posterior is 0.009.
  const double expected = 1.0 / (1.0 / before + 1.0 / 0.01);
  EXPECT_NEAR(l.filter()->covariance()(2, 2), expected, 1e-9);
}

TEST(RobotLocalizer, CountsMissedFramesAndLostStepsAndIgnoresRepeats) {
  const auto f = two_goals();
  Drive d;
  loc::RobotLocalizer l(config(d.truth, 0.01, 0.01), f);
  d.advance(4);
  l.add_odometry(d.steps);  // starts, one step
  // 20 more steps while the task did not run: the ring keeps 16, 4 are lost.
  d.advance(80);
  l.add_odometry(d.steps);
  EXPECT_EQ(l.counters().odometry_steps, 17u);
  EXPECT_EQ(l.counters().odometry_steps_lost, 4u);
  l.add_percepts(frame(3, ms(d.t_ms), d.truth, f, 0));
  l.add_percepts(frame(3, ms(d.t_ms), d.truth, f, 0));  // the same frame again
  l.add_percepts(frame(7, ms(d.t_ms), d.truth, f, 0));  // 4, 5, 6 overwritten unread
  EXPECT_EQ(l.counters().frames, 2u);
  EXPECT_EQ(l.counters().frames_missed, 3u);
  EXPECT_EQ(l.counters().goal_corners.offered, 4u);
  // A goal the field does not have, a corner above the horizon, a frame not processed:
  // nothing is offered to the filter.
  auto bad = frame(8, ms(d.t_ms), d.truth, f, 1);
  bad.goals[0].field_index = 5;
  l.add_percepts(bad);
  auto high = frame(9, ms(d.t_ms), d.truth, f, 1);
  high.goals[0].left.on_floor = false;
  high.goals[0].right.seen = false;
  l.add_percepts(high);
  auto wrong = frame(10, ms(d.t_ms), d.truth, f, 1);
  wrong.outcome = vision::FrameOutcome::wrong_format;
  l.add_percepts(wrong);
  EXPECT_EQ(l.counters().goal_corners.offered, 4u);
  EXPECT_EQ(l.counters().frames, 4u);
}

TEST(RobotLocalizer, AFarWrongCornerIsGatedAndCounted) {
  const auto f = two_goals();
  Drive d;
  loc::RobotLocalizer l(config(d.truth, 0.01, 0.01), f);
  d.advance(4);
  l.add_odometry(d.steps);
  auto p = frame(1, ms(d.t_ms), d.truth, f, 1);
  p.goals[0].left.distance_m += 1.0;  // a metre off: a false corner
  l.add_percepts(p);
  EXPECT_EQ(l.counters().goal_corners.offered, 2u);
  EXPECT_EQ(l.counters().goal_corners.accepted, 1u);
  EXPECT_EQ(l.counters().goal_corners.rejected, 1u);
  EXPECT_EQ(l.filter()->counters().gated, 1u);
  EXPECT_NEAR(l.estimate().pose.x_m, d.truth.x_m, 1e-3);
}

TEST(RobotLocalizer, AllocatesNothingPerCycle) {
  const auto f = two_goals();
  Drive d;
  loc::RobotLocalizer l(config(d.truth), f);
  hal::CompassSample s;
  const auto before = touchline::testing::heap_allocations();
  for (std::uint64_t k = 1; k <= 50; ++k) {
    d.advance(10);
    l.add_odometry(d.steps);
    s.stamp = ms(d.t_ms);
    s.variance_rad2 = 1e-3;
    l.add_compass(s);
    l.add_percepts(frame(k, ms(d.t_ms - 20), d.truth, f, 1));
    (void)l.estimate();
  }
  EXPECT_EQ(touchline::testing::heap_allocations() - before, 0u);
}

TEST(RobotLocalizer, RefusesABadConfiguration) {
  const auto f = two_goals();
  auto c = config({});
  c.corner_bearing_std_rad = 0.0;
  EXPECT_THROW(loc::RobotLocalizer(c, f), std::invalid_argument);
  c = config({});
  c.compass_offset_rad = std::nan("");
  EXPECT_THROW(loc::RobotLocalizer(c, f), std::invalid_argument);
  auto many = f;
  many.goals.resize(loc::RobotLocalizer::kMaxGoals + 1, f.goals[0]);
  EXPECT_THROW(loc::RobotLocalizer(config({}), many), std::invalid_argument);
}

TEST(ErrorStatistics, ErrorsSharesAndNees) {
  loc::ErrorStatistics e;
  loc::PoseEstimate est;
  est.covariance = {0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.01};
  // 5 cm off in x (NEES 0.25), then 20 cm off (NEES 4), then 40 cm off and 0.2 rad (NEES 20).
  est.pose = {0.05, 0.0, 0.0};
  e.add(est, {});
  est.pose = {0.0, 0.2, 0.0};
  e.add(est, {});
  est.pose = {0.4, 0.0, 0.2};
  e.add(est, {});
  EXPECT_EQ(e.samples(), 3u);
  EXPECT_NEAR(e.position_rmse_m(), std::sqrt((0.0025 + 0.04 + 0.16) / 3.0), 1e-12);
  EXPECT_NEAR(e.position_error_max_m(), 0.4, 1e-12);
  EXPECT_NEAR(e.heading_rmse_rad(), std::sqrt(0.04 / 3.0), 1e-12);
  EXPECT_NEAR(e.within_10cm(), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(e.within_30cm(), 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(e.nees_mean(), (0.25 + 4.0 + 20.0) / 3.0, 1e-9);
  EXPECT_NEAR(e.nees_within_95(), 2.0 / 3.0, 1e-12);
  // A singular covariance counts for the errors, not for the NEES.
  est.covariance = {};
  e.add(est, {});
  EXPECT_EQ(e.samples(), 4u);
  EXPECT_EQ(e.nees_samples(), 3u);
  EXPECT_NEAR(loc::ErrorStatistics::kNees95, loc::chi2_quantile(0.95, 3), 1e-9);
}

TEST(PoseInverse, UndoesAndComposes) {
  const hal::Pose2 a{0.4, -1.2, 2.9};
  const auto id = hal::compose(a, hal::inverse(a));
  EXPECT_NEAR(id.x_m, 0.0, 1e-15);
  EXPECT_NEAR(id.y_m, 0.0, 1e-15);
  EXPECT_NEAR(id.theta_rad, 0.0, 1e-15);
  const auto back = hal::compose(hal::inverse(a), a);
  EXPECT_NEAR(back.x_m, 0.0, 1e-15);
  EXPECT_NEAR(back.theta_rad, 0.0, 1e-15);
}

TEST(RobotLocalizer, TheCorrectionTurnsDeadReckoningIntoTheEstimate) {
  const auto f = two_goals();
  Drive d;
  loc::RobotLocalizer l(config(d.truth, 0.05, 0.05), f);
  // Dead reckoning that believes it went 20% further and turned a little: the steps carry
  // its pose; the corners pull the estimate to the truth.
  hal::Pose2 odometry = d.truth;
  loc::OdometrySteps steps(std::chrono::milliseconds(20));
  loc::OdometryIncrement u;
  u.stamp = ms(0);
  steps.add(u, odometry);
  for (std::uint64_t k = 1; k <= 60; ++k) {
    for (int i = 0; i < 4; ++i) {
      d.advance(1);
      u.stamp = ms(d.t_ms);
      u.dx_m = 0.0012;
      u.dtheta_rad = 0.0005;
      u.covariance = {1e-7, 0, 0, 0, 1e-7, 0, 0, 0, 1e-6};
      odometry = hal::compose(odometry, {u.dx_m * std::cos(u.dtheta_rad / 2), u.dx_m * std::sin(u.dtheta_rad / 2),
                                         u.dtheta_rad});
      steps.add(u, odometry);
    }
    l.add_odometry(steps);
    l.add_percepts(frame(k, ms(d.t_ms), d.truth, f, 1));
  }
  const auto corrected = hal::compose(l.correction(), odometry);
  EXPECT_NEAR(corrected.x_m, l.estimate().pose.x_m, 1e-12);
  EXPECT_NEAR(corrected.y_m, l.estimate().pose.y_m, 1e-12);
  EXPECT_NEAR(hal::wrap_angle(corrected.theta_rad - l.estimate().pose.theta_rad), 0.0, 1e-12);
  // Dead reckoning is 5 cm off; corrected, less than half of that (the filter trusts the
  // odometry's small covariance, and the corners' 5% range noise, as told).
  EXPECT_GT(std::abs(odometry.x_m - d.truth.x_m), 0.04);
  EXPECT_LT(std::abs(corrected.x_m - d.truth.x_m), 0.5 * std::abs(odometry.x_m - d.truth.x_m));
}

TEST(ErrorStatistics, OnAFieldWithAGridTheShareInTheTrueBlock) {
  field::Field f;
  f.grid = field::Grid{0.3, 10, 6};  // 3 m x 1.8 m, blocks from (-1.5, -0.9)
  loc::ErrorStatistics e(f);
  loc::PoseEstimate est;
  est.pose = {0.05, 0.05, 0.0};
  e.add(est, {0.1, 0.1, 0.0});  // same block
  est.pose = {0.29, 0.05, 0.0};
  e.add(est, {0.31, 0.05, 0.0});  // across a block edge: wrong, though 2 cm off
  est.pose = {5.0, 0.0, 0.0};
  e.add(est, {0.0, 0.0, 0.0});  // off the grid: wrong
  ASSERT_TRUE(e.correct_block_rate().has_value());
  EXPECT_NEAR(*e.correct_block_rate(), 1.0 / 3.0, 1e-12);
  EXPECT_FALSE(loc::ErrorStatistics().correct_block_rate().has_value());
  // Within half a block of the truth in x and y (the paper's robot at its block's centre):
  // the first two; not the 5 m one, nor one 16 cm off in y.
  est.pose = {0.0, 0.16, 0.0};
  e.add(est, {0.0, 0.0, 0.0});
  ASSERT_TRUE(e.centred_block_rate().has_value());
  EXPECT_NEAR(*e.centred_block_rate(), 2.0 / 4.0, 1e-12);
  EXPECT_FALSE(loc::ErrorStatistics().centred_block_rate().has_value());
}

TEST(RobotLocalizer, WholePolesGiveBearingsFromTheCamera) {
  // Two poles beside the field; the camera 5 cm ahead of the centre. Exact bearings from
  // the camera correct a wrong start; a pole cut by the frame is not used.
  field::Field f = two_goals();
  field::Pole a, b;
  a.position = {0.0, 1.2};
  b.position = {0.0, -1.2};
  f.poles = {a, b};
  Drive d;
  auto cfg = config({d.truth.x_m + 0.04, d.truth.y_m - 0.03, 0.03}, 0.1, 0.1);
  cfg.use_goal_corners = false;
  cfg.camera_forward_m = 0.05;
  cfg.pole_bearing_std_rad = 0.002;
  loc::RobotLocalizer l(cfg, f);
  for (std::uint64_t k = 1; k <= 60; ++k) {
    d.advance(4);
    l.add_odometry(d.steps);
    vision::Percepts p;
    p.sequence = k;
    p.capture_time = ms(d.t_ms);
    p.outcome = vision::FrameOutcome::processed;
    p.pole_count = 2;
    const double cx = d.truth.x_m + 0.05 * std::cos(d.truth.theta_rad);
    const double cy = d.truth.y_m + 0.05 * std::sin(d.truth.theta_rad);
    for (std::size_t i = 0; i < 2; ++i) {
      p.poles[i].field_index = static_cast<std::uint8_t>(i);
      p.poles[i].observation.complete = k % 5 != 0;  // every fifth frame cuts them
      p.poles[i].bearing_rad =
          std::atan2(f.poles[i].position[1] - cy, f.poles[i].position[0] - cx) - d.truth.theta_rad;
    }
    l.add_percepts(p);
  }
  EXPECT_EQ(l.counters().poles.offered, 96u);
  EXPECT_EQ(l.counters().poles.accepted, 96u);
  EXPECT_NEAR(l.estimate().pose.x_m, d.truth.x_m, 2e-3);
  EXPECT_NEAR(l.estimate().pose.y_m, d.truth.y_m, 1e-3);
  EXPECT_NEAR(l.estimate().pose.theta_rad, d.truth.theta_rad, hal::deg_to_rad(0.1));
}
