// The Ball Blaster state machine on its own: the search's stop-and-look, placing a ball
// from the pose at its frame's capture, the obstacle rule, timeouts, and whole goals in
// a small kinematic world that stands in for the robot.

#include "touchline/behaviour/ball_blaster_strategy.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "heap_counter.hpp"

namespace behaviour = touchline::behaviour;
namespace hal = touchline::hal;
using behaviour::BallBlasterState;
using behaviour::HeadRequest;

namespace {

// The Ball Blaster field of boards/fields/ballblaster.toml: yellow goal at +x.
behaviour::BallBlasterConfig field_config() {
  behaviour::BallBlasterConfig c;
  c.attack_goal = {0.915, 0.0, std::numbers::pi};
  c.goal_depth_m = 0.1;
  c.field_length_m = 1.83;
  c.field_width_m = 1.22;
  c.head_tilt_min_rad = -0.7;
  behaviour::set_rectangle_walls(c.stall, c.field_length_m, c.field_width_m);
  return c;
}

hal::Timestamp at(double s) { return hal::Timestamp::from_seconds(s); }

// A unicycle with a pan head, a ball that rolls nowhere until the roller takes it, a
// camera that sees the ball in its 60-degree view when neither it nor the body moves
// much, and a goal line at x = 0.915 between y = +-0.25.
struct KinematicWorld {
  hal::Pose2 pose{-0.6, -0.35, 0.0};
  std::array<double, 2> ball{0.3, 0.25};
  bool held = false;
  double pan = 0.0, tilt = 0.0;
  bool head_moving = false;
  std::uint64_t frame = 0;
  int goals = 0;
  std::vector<std::array<double, 2>> respawns = {{-0.4, 0.3}, {0.2, -0.3}, {-0.5, -0.2}, {0.0, 0.35}, {0.4, 0.0}};

  behaviour::StrategyInput sense(double t) {
    behaviour::StrategyInput in;
    in.now = at(t);
    in.pose = pose;
    in.ball_held = held;
    in.head_pan_rad = pan;
    in.head_moving = head_moving;
    // A frame every 50 ms, exposed 20 ms ago (the pose then is close enough here).
    if (std::fmod(t + 1e-9, 0.05) < 0.02) {
      ++frame;
      in.ball.frame = frame;
      const double dx = ball[0] - pose.x_m, dy = ball[1] - pose.y_m;
      const double range = std::hypot(dx, dy);
      const double bearing = hal::wrap_angle(std::atan2(dy, dx) - pose.theta_rad);
      const bool in_view = std::abs(hal::wrap_angle(bearing - pan)) < 0.5 && range > 0.15 && range < 1.6;
      in.ball.seen = in_view && !held && !head_moving && std::abs(turn_) < 1.0;
      in.ball.capture_time = at(t);
      in.ball.bearing_rad = bearing;
      in.ball.distance_m = range;
    } else {
      in.ball.frame = frame;
    }
    return in;
  }

  void act(const behaviour::StrategyOutput& out, double dt) {
    head_moving = std::abs(out.head.pan_rad - pan) > 0.01 || std::abs(out.head.tilt_rad - tilt) > 0.01;
    const double step = 2.0 * dt;  // the head's 2 rad/s
    pan += std::clamp(out.head.pan_rad - pan, -step, step);
    tilt += std::clamp(out.head.tilt_rad - tilt, -step, step);
    turn_ = out.twist.omega_rad_s;
    pose.theta_rad = hal::wrap_angle(pose.theta_rad + out.twist.omega_rad_s * dt);
    pose.x_m = std::clamp(pose.x_m + out.twist.vx_m_s * std::cos(pose.theta_rad) * dt, -0.815, 1.0);
    pose.y_m = std::clamp(pose.y_m + out.twist.vx_m_s * std::sin(pose.theta_rad) * dt, -0.51, 0.51);
    const double reach = 0.121;
    const double dx = ball[0] - pose.x_m, dy = ball[1] - pose.y_m;
    if (!held && std::hypot(dx, dy) < reach + 0.03 &&
        std::abs(hal::wrap_angle(std::atan2(dy, dx) - pose.theta_rad)) < 0.5) {
      held = true;
    }
    if (held) ball = {pose.x_m + reach * std::cos(pose.theta_rad), pose.y_m + reach * std::sin(pose.theta_rad)};
    if (ball[0] > 0.915 + 0.021 && std::abs(ball[1]) < 0.25) {
      ++goals;
      held = false;
      ball = respawns[static_cast<std::size_t>(goals - 1) % respawns.size()];
    }
  }

 private:
  double turn_ = 0.0;
};

}  // namespace

TEST(BallBlasterStrategy, ScoresGoalsInAKinematicWorldPassingThroughEveryState) {
  behaviour::BallBlasterStrategy strategy(field_config());
  KinematicWorld world;
  std::vector<BallBlasterState> sequence;
  const double dt = 0.02;
  for (double t = 0.0; t < 90.0; t += dt) {
    const auto out = strategy.step(world.sense(t));
    if (sequence.empty() || sequence.back() != out.state) sequence.push_back(out.state);
    world.act(out, dt);
  }
  EXPECT_GE(world.goals, 4) << "goals in 90 s";
  EXPECT_EQ(strategy.counters().goals_believed, static_cast<std::uint64_t>(world.goals));
  EXPECT_EQ(strategy.counters().balls_taken, static_cast<std::uint64_t>(world.goals) +
                                                  (strategy.state() >= BallBlasterState::scan_for_goal &&
                                                           strategy.state() <= BallBlasterState::score
                                                       ? 1u
                                                       : 0u));
  // The first goal, in the report's order (ADJUST TO BALL may hand back to GO TO BALL).
  const std::vector<BallBlasterState> first = {BallBlasterState::start,         BallBlasterState::go_to_ball,
                                               BallBlasterState::adjust_to_ball, BallBlasterState::scan_for_goal,
                                               BallBlasterState::adjust_to_goal, BallBlasterState::score,
                                               BallBlasterState::goal_gesture,   BallBlasterState::find_ball};
  ASSERT_GE(sequence.size(), first.size());
  for (std::size_t i = 0; i < first.size(); ++i) {
    EXPECT_EQ(sequence[i], first[i]) << "state " << i << ": " << behaviour::to_string(sequence[i]);
  }
  for (std::size_t i = 0; i < behaviour::kBallBlasterStates; ++i) {
    EXPECT_GT(strategy.counters().entered[i], 0u) << behaviour::to_string(static_cast<BallBlasterState>(i));
  }
}

TEST(BallBlasterStrategy, FindBallHoldsTheHeadStillAtEachLookThenTurnsTheBody) {
  auto c = field_config();
  c.look_hold_s = 0.2;
  behaviour::BallBlasterStrategy strategy(c);
  behaviour::StrategyInput in;
  in.pose = {0.0, 0.0, 0.0};
  // START ends after 3 s away from the middle... here it is at the middle: FIND BALL at once.
  double t = 0.0;
  auto out = strategy.step(in);
  ASSERT_EQ(out.state, BallBlasterState::find_ball);
  struct Look {
    double pan, tilt, from, to;
  };
  std::vector<Look> looks;
  double first_turn = -1.0;
  for (int i = 1; i < 200 && first_turn < 0.0; ++i) {
    t = i * 0.02;
    in.now = at(t);
    in.head_pan_rad = out.head.pan_rad;  // the head got there in one cycle
    in.head_moving = false;
    out = strategy.step(in);
    if (out.twist.omega_rad_s != 0.0) {
      first_turn = t;
      break;
    }
    if (looks.empty() || looks.back().pan != out.head.pan_rad || looks.back().tilt != out.head.tilt_rad) {
      looks.push_back({out.head.pan_rad, out.head.tilt_rad, t, t});
    }
    looks.back().to = t;
  }
  ASSERT_EQ(looks.size(), 4u);
  EXPECT_DOUBLE_EQ(looks[0].tilt, c.head_tilt_min_rad);  // first at its feet
  EXPECT_DOUBLE_EQ(looks[1].pan, 0.9);
  EXPECT_DOUBLE_EQ(looks[2].pan, 0.0);
  EXPECT_DOUBLE_EQ(looks[3].pan, -0.9);
  for (const auto& l : looks) EXPECT_GE(l.to - l.from + 0.02, 0.2 - 1e-9);  // held still at least look_hold_s
  EXPECT_GT(first_turn, 0.0);
  EXPECT_EQ(out.state, BallBlasterState::find_ball);
  EXPECT_EQ(out.twist.vx_m_s, 0.0);  // on the spot
}

TEST(BallBlasterStrategy, AMovingHeadRestartsTheHold) {
  auto c = field_config();
  c.look_hold_s = 0.2;
  behaviour::BallBlasterStrategy strategy(c);
  behaviour::StrategyInput in;
  auto out = strategy.step(in);
  in.head_moving = true;  // never settles
  for (int i = 1; i < 100; ++i) {
    in.now = at(i * 0.02);
    in.head_pan_rad = out.head.pan_rad;
    out = strategy.step(in);
    EXPECT_DOUBLE_EQ(out.head.tilt_rad, c.head_tilt_min_rad) << "moved on to the next look at " << i;
    EXPECT_EQ(out.twist.omega_rad_s, 0.0);
  }
}

TEST(BallBlasterStrategy, PlacesABallFromThePoseWhenItsFrameWasExposed) {
  behaviour::BallBlasterStrategy strategy(field_config());
  behaviour::StrategyInput in;
  // Turning on the spot at 1 rad/s: 20 cycles of poses.
  for (int i = 0; i <= 20; ++i) {
    in.now = at(i * 0.02);
    in.pose = {0.0, 0.0, i * 0.02};
    if (i == 20) {
      // Exposed 200 ms ago (the pose then: theta 0.2), the ball 1 m away at 0.1 rad left.
      in.ball = {7, true, at(0.2), 0.1, 1.0};
    }
    (void)strategy.step(in);
  }
  const auto ball = strategy.ball_estimate();
  EXPECT_NEAR(ball[0], std::cos(0.3), 1e-9);
  EXPECT_NEAR(ball[1], std::sin(0.3), 1e-9);
  EXPECT_EQ(strategy.state(), BallBlasterState::go_to_ball);
}

TEST(BallBlasterStrategy, TheSonarStopsItAndTurnsItAwayThenItRunsPast) {
  auto c = field_config();
  c.cruise_speed_m_s = 0.25;
  c.adjust_distance_m = 0.2;
  behaviour::BallBlasterStrategy strategy(c);
  behaviour::StrategyInput in;
  in.pose = {-0.6, 0.0, 0.0};
  in.ball = {1, true, at(0.0), 0.0, 1.2};  // ahead, 1.2 m
  auto out = strategy.step(in);
  in.now = at(0.02);
  out = strategy.step(in);
  ASSERT_EQ(out.state, BallBlasterState::go_to_ball);
  EXPECT_GT(out.twist.vx_m_s, 0.2);
  in.sonar_m = 0.1;  // something 10 cm ahead, the ball beyond it
  in.now = at(0.04);
  out = strategy.step(in);
  EXPECT_EQ(out.twist.vx_m_s, 0.0);
  EXPECT_GT(out.twist.omega_rad_s, 0.0);
  EXPECT_EQ(strategy.counters().obstacle_stops, 1u);
  in.sonar_m = 2.0;  // clear: 25 cm straight on, at cruise speed (1 s)
  for (int i = 3; i < 50; ++i) {
    in.now = at(i * 0.02);
    out = strategy.step(in);
    EXPECT_EQ(out.twist.omega_rad_s, 0.0) << i;
    EXPECT_DOUBLE_EQ(out.twist.vx_m_s, 0.25);
  }
  in.now = at(1.1);
  out = strategy.step(in);
  EXPECT_EQ(out.state, BallBlasterState::go_to_ball);
  // The ball itself, seen by the sonar (at the body's front) at its distance, is no obstacle.
  in.ball = {2, true, at(1.1), 0.0, 0.25};
  in.sonar_m = 0.12;
  in.now = at(1.12);
  out = strategy.step(in);
  EXPECT_GT(out.twist.vx_m_s, 0.0);
  EXPECT_EQ(strategy.counters().obstacle_stops, 1u);
}

TEST(BallBlasterStrategy, ABallLostOnTheWayIsLookedForAgainAndOneLostAtTheGoalIsAGoal) {
  for (const double x : {0.0, 0.75}) {
    behaviour::BallBlasterStrategy strategy(field_config());
    behaviour::StrategyInput in;
    in.pose = {x, 0.0, 0.0};
    in.ball_held = true;  // at the roller from the start: ADJUST TO BALL takes it in 0.3 s
    BallBlasterState state = BallBlasterState::start;
    double t = 0.0;
    for (; t < 5.0 && state != BallBlasterState::score; t += 0.02) {
      in.now = at(t);
      state = strategy.step(in).state;
    }
    ASSERT_EQ(state, BallBlasterState::score) << "x " << x;
    in.ball_held = false;
    for (int i = 0; i < 10; ++i) {  // 0.2 s: more than the 0.1 s a sensor may blink
      t += 0.02;
      in.now = at(t);
      state = strategy.step(in).state;
    }
    if (x > 0.5) {
      EXPECT_EQ(state, BallBlasterState::goal_gesture);
      EXPECT_EQ(strategy.counters().goals_believed, 1u);
    } else {
      EXPECT_EQ(state, BallBlasterState::find_ball);
      EXPECT_EQ(strategy.counters().balls_lost, 1u);
    }
  }
}

TEST(BallBlasterStrategy, AStateThatLastsTooLongStartsOverFromTheSearch) {
  auto c = field_config();
  c.state_timeout_s = 2.0;
  behaviour::BallBlasterStrategy strategy(c);
  behaviour::StrategyInput in;
  in.pose = {-0.6, 0.0, 0.0};
  BallBlasterState state = BallBlasterState::start;
  // The ball keeps being seen 1 m ahead, but the robot never gets closer (stuck).
  for (int i = 0; i < 150; ++i) {
    in.now = at(i * 0.02);
    in.ball = {static_cast<std::uint64_t>(i + 1), true, in.now, 0.0, 1.0};
    state = strategy.step(in).state;
    if (strategy.counters().timeouts > 0) break;
  }
  EXPECT_EQ(strategy.counters().timeouts, 1u);
  EXPECT_EQ(state, BallBlasterState::find_ball);
}

TEST(BallBlasterStrategy, StepsWithoutAllocating) {
  behaviour::BallBlasterStrategy strategy(field_config());
  KinematicWorld world;
  for (double t = 0.0; t < 1.0; t += 0.02) world.act(strategy.step(world.sense(t)), 0.02);
  // The world's own steps allocate nothing either (its respawn list is made up front).
  const auto before = touchline::testing::heap_allocations();
  for (double t = 1.0; t < 30.0; t += 0.02) world.act(strategy.step(world.sense(t)), 0.02);
  EXPECT_EQ(touchline::testing::heap_allocations() - before, 0u);
}

TEST(BallBlasterStrategy, RefusesAFieldWithoutSizeOrAZeroSpeed) {
  auto c = field_config();
  c.field_length_m = 0.0;
  EXPECT_THROW(behaviour::BallBlasterStrategy{c}, std::invalid_argument);
  c = field_config();
  c.carry_turn_rate_rad_s = 0.0;
  EXPECT_THROW(behaviour::BallBlasterStrategy{c}, std::invalid_argument);
}

// An opponent stands off the line to the ball, where the sonar's cone does not reach: the
// body is held against it while the wheels turn on, and the sonar goes on seeing the far
// wall. The stall detector notices, the robot backs off, turns to the ball's side and
// runs past; without the recovery it stays held (the detector still counts).
TEST(BallBlasterStrategy, HeldByAnOpponentItsSonarMissesItStallsBacksOffAndGoesRoundToTheBall) {
  for (const bool recovery : {true, false}) {
    SCOPED_TRACE(recovery ? "with the recovery" : "without");
    auto c = field_config();
    c.stall_recovery = recovery;
    behaviour::BallBlasterStrategy strategy(c);
    const behaviour::StallDetector walls(c.stall);  // for its model of the sonar's echo
    hal::Pose2 pose{-0.6, 0.0, 0.0};
    hal::Pose2 wheels = pose;    // dead reckoning: it moves whenever the wheels do
    hal::Pose2 believed = pose;  // the filter's: the wheels', until a stall's travel is taken back
    std::uint64_t stalls = 0;
    const std::array<double, 2> opponent{-0.2, 0.12};
    const std::array<double, 2> ball{0.3, 0.0};
    const double dt = 0.02, contact = 0.1 + 0.09;
    double held_s = 0.0, pan = 0.0, taken_at = -1.0;
    std::uint64_t frame = 0;
    for (double t = 0.0; t < 20.0 && taken_at < 0.0; t += dt) {
      behaviour::StrategyInput in;
      in.now = at(t);
      in.pose = believed;
      in.wheel_pose = wheels;
      in.head_pan_rad = pan;
      // The sonar on the front rim sees the field's walls across its cone, from where the
      // robot truly is.
      in.sonar_m = walls.expected_echo(pose).range_m;
      const double range = std::hypot(ball[0] - pose.x_m, ball[1] - pose.y_m);
      const double bearing = hal::wrap_angle(std::atan2(ball[1] - pose.y_m, ball[0] - pose.x_m) - pose.theta_rad);
      in.ball = {++frame, std::abs(hal::wrap_angle(bearing - pan)) < 0.5 && range > 0.15, at(t), bearing, range};
      in.ball_held = range < 0.15 && std::abs(bearing) < 0.5;
      if (in.ball_held) taken_at = t;
      const auto out = strategy.step(in);
      pan = out.head.pan_rad;
      const auto move = [&](hal::Pose2 p) {
        p.theta_rad = hal::wrap_angle(p.theta_rad + out.twist.omega_rad_s * dt);
        p.x_m += out.twist.vx_m_s * std::cos(p.theta_rad) * dt;
        p.y_m += out.twist.vx_m_s * std::sin(p.theta_rad) * dt;
        return p;
      };
      wheels = move(wheels);
      believed = move(believed);
      if (strategy.counters().stalls != stalls) {  // the filter takes the stall's travel back
        stalls = strategy.counters().stalls;
        believed = pose;
      }
      const hal::Pose2 next = move(pose);
      if (std::hypot(next.x_m - opponent[0], next.y_m - opponent[1]) < contact) {
        pose.theta_rad = next.theta_rad;  // held: it may turn, not move
        held_s += dt;
      } else {
        pose = next;
      }
    }
    EXPECT_GE(strategy.counters().stalls, 1u);
    if (recovery) {
      EXPECT_GT(taken_at, 0.0) << "the ball reached";
      EXPECT_LT(held_s, 3.0) << "held against the opponent, in all";
    } else {
      EXPECT_LT(taken_at, 0.0);
      EXPECT_GT(held_s, 10.0);
    }
  }
}

// A ball it cannot see (hidden behind another robot): FIND BALL looks and turns round once
// and more, then drives to the quarter of the field across from it and looks again.
TEST(BallBlasterStrategy, FindBallLooksFromAnotherQuarterWhenTurningRoundFindsNothing) {
  behaviour::BallBlasterStrategy strategy(field_config());
  hal::Pose2 pose{-0.4, -0.3, 0.0};
  double pan = 0.0;
  const double dt = 0.02;
  double moved_at = -1.0;
  for (double t = 0.0; t < 40.0; t += dt) {
    behaviour::StrategyInput in;
    in.now = at(t);
    in.pose = pose;
    in.wheel_pose = pose;
    in.head_pan_rad = pan;
    const auto out = strategy.step(in);
    pan = out.head.pan_rad;
    pose.theta_rad = hal::wrap_angle(pose.theta_rad + out.twist.omega_rad_s * dt);
    pose.x_m += out.twist.vx_m_s * std::cos(pose.theta_rad) * dt;
    pose.y_m += out.twist.vx_m_s * std::sin(pose.theta_rad) * dt;
    if (moved_at < 0.0 && std::hypot(pose.x_m - 0.4575, pose.y_m - 0.305) < 0.2) moved_at = t;
    if (t > 3.0) {
      EXPECT_EQ(out.state, BallBlasterState::find_ball) << t;  // START hands over at 3 s
    }
  }
  EXPECT_GT(moved_at, 5.0) << "it looked first";
  EXPECT_LT(moved_at, 30.0) << "it drove to (0.46, 0.31), the quarter across";
}

// The potential field before a target it cannot reach (a ball seen beyond the end wall,
// through a gap the field does not have): the wall's push and the ball's pull cancel at
// the wall. Coming no nearer for 3 s, the robot turns to one side and runs on, rather
// than stand there for the rest of the state.
TEST(BallBlasterStrategy, ThePotentialFieldGoesRoundWhenItComesNoNearerItsTarget) {
  auto c = field_config();
  c.planner = behaviour::BallBlasterConfig::Planner::potential_field;
  c.state_timeout_s = 60.0;
  behaviour::BallBlasterStrategy strategy(c);
  const behaviour::StallDetector walls(c.stall);  // for its model of the sonar's echo
  hal::Pose2 pose{0.2, 0.0, 0.0};
  const std::array<double, 2> ball{1.3, 0.0};
  const double dt = 0.02;
  double pan = 0.0, nearest_wall = 1.0, still_for = 0.0, longest_still = 0.0;
  std::uint64_t frame = 0;
  for (double t = 0.0; t < 20.0; t += dt) {
    behaviour::StrategyInput in;
    in.now = at(t);
    in.pose = pose;
    in.wheel_pose = pose;
    in.head_pan_rad = pan;
    const double range = std::hypot(ball[0] - pose.x_m, ball[1] - pose.y_m);
    const double bearing = hal::wrap_angle(std::atan2(ball[1] - pose.y_m, ball[0] - pose.x_m) - pose.theta_rad);
    in.ball = {++frame, std::abs(hal::wrap_angle(bearing - pan)) < 0.5, at(t), bearing, range};
    in.sonar_m = walls.expected_echo(pose).range_m;
    const auto out = strategy.step(in);
    pan = out.head.pan_rad;
    if (t > 1.0 && out.state == BallBlasterState::go_to_ball) {
      still_for = std::abs(out.twist.vx_m_s) < 0.02 && std::abs(out.twist.omega_rad_s) < 0.05 ? still_for + dt : 0.0;
      longest_still = std::max(longest_still, still_for);
    }
    pose.theta_rad = hal::wrap_angle(pose.theta_rad + out.twist.omega_rad_s * dt);
    pose.x_m += out.twist.vx_m_s * std::cos(pose.theta_rad) * dt;
    pose.y_m += out.twist.vx_m_s * std::sin(pose.theta_rad) * dt;
    nearest_wall = std::min(nearest_wall, 0.915 - pose.x_m);
  }
  EXPECT_GE(strategy.counters().no_progress, 1u);
  EXPECT_GT(nearest_wall, 0.1 - 1e-9) << "into the wall";  // the body's radius
  EXPECT_LT(longest_still, 4.0) << "stood before the wall";
}
