#include "touchline/behaviour/ball_blaster_strategy.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace touchline::behaviour {

std::string_view to_string(BallBlasterState s) {
  switch (s) {
    case BallBlasterState::start: return "start";
    case BallBlasterState::find_ball: return "find_ball";
    case BallBlasterState::go_to_ball: return "go_to_ball";
    case BallBlasterState::adjust_to_ball: return "adjust_to_ball";
    case BallBlasterState::scan_for_goal: return "scan_for_goal";
    case BallBlasterState::adjust_to_goal: return "adjust_to_goal";
    case BallBlasterState::score: return "score";
    case BallBlasterState::goal_gesture: return "goal_gesture";
  }
  return "?";
}

namespace {
// FIND BALL's head angles: down at the robot's feet (a ball just lost is there, too near
// for the far looks), then left, ahead and right. With a 60-degree lens they cover about
// 165 degrees; the body then turns 150 degrees, so that successive rounds overlap.
struct Look {
  double pan_rad;
  bool near;  // at the lowest tilt, else at the search tilt
};
constexpr std::array<Look, 4> kLooks = {{{0.0, true}, {0.9, false}, {0.0, false}, {-0.9, false}}};
constexpr double kSearchTurnRad = 2.6;
constexpr int kTurnsBeforeRelocating = 3;  // 4 x 150 degrees of looking: round once and more
constexpr double kRelocatedWithinM = 0.15;
constexpr double kRelocateS = 6.0;         // driving to the next search spot, at most
constexpr double kGoalAlignedRad = 0.07;  // ADJUST TO GOAL is done at about 4 degrees
constexpr double kGestureSpinRad = 2.0 * std::numbers::pi;
constexpr double kScoredWithinM = 0.3;  // lost this close to the goal line: a goal
constexpr double kCaptureS = 0.3;       // the sensors see the ball this long: it is in the roller
constexpr double kLostS = 0.1;          // ... and miss it this long: it is gone
constexpr double kOffAimRad = 0.6;        // SCORE: turned further off the goal, adjust again ...
constexpr double kFieldOffAimRad = 1.6;   // ... or this, down the potential field
constexpr double kNoProgressS = 3.0;      // the potential field: this long without coming ...
constexpr double kProgressM = 0.05;       // ... this much nearer the target is a saddle
constexpr double kStallAgainS = 10.0;   // a stall this soon after one ...
constexpr double kStallAgainM = 0.3;    // ... this near it: the same obstacle, the detour on its other side

std::size_t index(BallBlasterState s) { return static_cast<std::size_t>(s); }
}  // namespace

namespace {
PotentialFieldConfig sized(const BallBlasterConfig& c) {
  PotentialFieldConfig f = c.field;
  f.field_length_m = c.field_length_m;
  f.field_width_m = c.field_width_m;
  f.heading_gain_per_s = c.heading_gain_per_s;
  return f;
}

}  // namespace

BallBlasterStrategy::BallBlasterStrategy(const BallBlasterConfig& config)
    : config_(config), field_(sized(config)), stall_(config.stall) {
  if (!(config.field_length_m > 0.0) || !(config.field_width_m > 0.0)) {
    throw std::invalid_argument("ball blaster strategy: the field needs a positive length and width");
  }
  if (!(config.cruise_speed_m_s > 0.0) || !(config.approach_speed_m_s > 0.0) || !(config.turn_rate_rad_s > 0.0) ||
      !(config.carry_turn_rate_rad_s > 0.0) || !(config.heading_gain_per_s > 0.0) ||
      !(config.back_off_speed_m_s > 0.0) || !(config.back_off_m >= 0.0) || !(config.detour_m >= 0.0)) {
    throw std::invalid_argument(
        "ball blaster strategy: speeds, turn rates and the heading gain must be positive, the back-off and detour not "
        "negative");
  }
}

StrategyOutput BallBlasterStrategy::step(const StrategyInput& in) {
  if (!started_) {
    started_ = true;
    entered_at_ = in.now;
    last_step_ = in.now;
    ++counters_.entered[index(state_)];
  }
  counters_.seconds[index(state_)] += since(in, last_step_);
  last_step_ = in.now;
  remember_pose(in);
  take_ball_percept(in);
  if (stall_.update(in.now, in.wheel_pose, in.pose, in.sonar_m)) on_stall(in);
  // The sonar's echoes become the potential field's obstacles, but for the ball itself.
  if (config_.planner == BallBlasterConfig::Planner::potential_field && ball_known_) {
    const double ball_gap = range_bearing(in.pose, ball_)[0] - config_.sonar_forward_m;
    if (std::abs(in.sonar_m - ball_gap) > 0.08) field_.add_echo(in.now, in.pose, config_.sonar_forward_m, in.sonar_m);
  } else if (config_.planner == BallBlasterConfig::Planner::potential_field) {
    field_.add_echo(in.now, in.pose, config_.sonar_forward_m, in.sonar_m);
  }
  if (in.ball_held != ball_held_) {
    ball_held_ = in.ball_held;
    held_changed_at_ = in.now;
  }

  Act act{state_, {}, {}};
  switch (state_) {
    case State::start: act = start(in); break;
    case State::find_ball: act = find_ball(in); break;
    case State::go_to_ball: act = go_to_ball(in); break;
    case State::adjust_to_ball: act = adjust_to_ball(in); break;
    case State::scan_for_goal: act = scan_for_goal(in); break;
    case State::adjust_to_goal: act = adjust_to_goal(in); break;
    case State::score: act = score(in); break;
    case State::goal_gesture: act = goal_gesture(in); break;
  }
  // After a stall the body backs off whatever the state wants; the state's head request stands.
  if (hal::BodyTwist back; recover(in, back)) act.twist = back;
  // Stuck (against a wall, behind the opponent): start again from the search.
  if (act.next == state_ && state_ != State::find_ball && since(in, entered_at_) > config_.state_timeout_s) {
    ++counters_.timeouts;
    act.next = State::find_ball;
  }
  if (act.next != state_) {
    state_ = act.next;
    entered_at_ = in.now;
    ++counters_.entered[index(state_)];
    look_index_ = 0;
    look_since_ = in.now;
    turning_ = false;
    facing_ = false;
    avoiding_ = false;
    detour_until_ = in.now;
    spinning_ = false;
    spun_rad_ = 0.0;
    relocating_ = false;
    search_turns_ = 0;
    progress_known_ = false;
  }
  return {act.twist, act.head, state_};
}

// START: towards the middle of the field, looking ahead, until the ball is seen.
BallBlasterStrategy::Act BallBlasterStrategy::start(const StrategyInput& in) {
  const HeadRequest ahead{HeadRequest::Mode::look, 0.0, config_.search_tilt_rad};
  if (in.ball_held) return {State::adjust_to_ball, {}, ahead};  // at the roller already: take it
  if (ball_fresh(in)) return {State::go_to_ball, {}, ahead};
  const auto [range, bearing] = range_bearing(in.pose, {0.0, 0.0});
  if (range < 0.25 || since(in, entered_at_) > 3.0) return {State::find_ball, {}, ahead};
  return {State::start, drive_towards(in.pose, {0.0, 0.0}, config_.cruise_speed_m_s, config_.turn_rate_rad_s), ahead};
}

// FIND BALL: stop and look (left, ahead, right), then turn the body on, and look again.
BallBlasterStrategy::Act BallBlasterStrategy::find_ball(const StrategyInput& in) {
  if (in.ball_held) return {State::adjust_to_ball, {}, {HeadRequest::Mode::look, 0.0, config_.head_tilt_min_rad}};
  if (ball_fresh(in)) {
    const auto [range, bearing] = range_bearing(in.pose, ball_);
    return {State::go_to_ball, {}, look_at_floor(range, bearing)};
  }
  // Turned round without seeing it (hidden behind another robot, perhaps): look from
  // another part of the field.
  if (relocating_) {
    const auto [range, bearing] = range_bearing(in.pose, relocate_to_);
    if (range > kRelocatedWithinM && since(in, relocate_since_) < kRelocateS) {
      return {State::find_ball, plan(in, relocate_to_, range, config_.cruise_speed_m_s, config_.turn_rate_rad_s),
              {HeadRequest::Mode::look, 0.0, config_.search_tilt_rad}};
    }
    relocating_ = false;
    search_turns_ = 0;
    look_index_ = 0;
    look_since_ = in.now;
  }
  if (turning_) {
    const double error = hal::wrap_angle(turn_goal_rad_ - in.pose.theta_rad);
    if (std::abs(error) > 0.1) {
      const double w = std::clamp(config_.heading_gain_per_s * error, -config_.turn_rate_rad_s, config_.turn_rate_rad_s);
      return {State::find_ball, {0.0, 0.0, w}, {HeadRequest::Mode::look, 0.0, config_.search_tilt_rad}};
    }
    turning_ = false;
    look_index_ = 0;
    look_since_ = in.now;
  }
  const Look& at = kLooks[look_index_];
  const double pan = std::clamp(at.pan_rad, -config_.head_pan_limit_rad, config_.head_pan_limit_rad);
  const HeadRequest look{HeadRequest::Mode::look, pan, at.near ? config_.head_tilt_min_rad : config_.search_tilt_rad};
  // The hold starts once the head is there and still: a moving camera smears the ball.
  if (in.head_moving || std::abs(in.head_pan_rad - pan) > 0.05) {
    look_since_ = in.now;
  } else if (since(in, look_since_) >= config_.look_hold_s) {
    if (++look_index_ == kLooks.size()) {
      // Towards where the ball was last seen, if it ever was.
      if (ball_known_) search_direction_ = range_bearing(in.pose, ball_)[1] >= 0.0 ? 1.0 : -1.0;
      if (++search_turns_ > kTurnsBeforeRelocating) {
        // The search spot farthest from here: a quarter of the field in from two walls.
        const double sx = config_.field_length_m / 4.0, sy = config_.field_width_m / 4.0;
        relocate_to_ = {in.pose.x_m > 0.0 ? -sx : sx, in.pose.y_m > 0.0 ? -sy : sy};
        relocating_ = true;
        relocate_since_ = in.now;
        progress_known_ = false;  // a new target: its own progress
        field_.clear_gap();
        return {State::find_ball, {}, look};
      }
      turning_ = true;
      turn_goal_rad_ = hal::wrap_angle(in.pose.theta_rad + search_direction_ * kSearchTurnRad);
      look_index_ = 0;
    }
    look_since_ = in.now;
  }
  return {State::find_ball, {}, look};
}

// GO TO BALL: drive at it, the head on it; round an obstacle the sonar sees first.
BallBlasterStrategy::Act BallBlasterStrategy::go_to_ball(const StrategyInput& in) {
  const auto [range, bearing] = range_bearing(in.pose, ball_);
  const HeadRequest head = look_at_floor(range, bearing);
  if (in.ball_held) return {State::adjust_to_ball, {}, head};  // at the roller already: take it
  if (!ball_fresh(in)) return {State::find_ball, {}, head};
  if (range < config_.adjust_distance_m) return {State::adjust_to_ball, {}, head};
  field_.clear_gap();
  return {State::go_to_ball, plan(in, ball_, range, config_.cruise_speed_m_s, config_.turn_rate_rad_s), head};
}

// ADJUST TO BALL: face it on the spot, then creep on until the roller has it.
BallBlasterStrategy::Act BallBlasterStrategy::adjust_to_ball(const StrategyInput& in) {
  const auto [range, bearing] = range_bearing(in.pose, ball_);
  const HeadRequest head = look_at_floor(range, bearing);
  // The sensors see the ball a few centimetres before the roller touches it: creep on
  // until they have seen it throughout kCaptureS.
  if (held_for(in) >= kCaptureS) {
    ++counters_.balls_taken;
    ball_known_ = false;
    return {State::scan_for_goal, {}, head};
  }
  if (in.ball_held) return {State::adjust_to_ball, {config_.approach_speed_m_s, 0.0, 0.0}, head};
  // It rolled away (seen again, further off).
  if (ball_fresh(in) && range > config_.adjust_distance_m + 0.15) return {State::go_to_ball, {}, head};
  if (facing_ && std::abs(bearing) > 0.35) facing_ = false;  // pushed aside: face it again
  if (!facing_) {
    if (std::abs(bearing) < config_.adjust_tolerance_rad) {
      facing_ = true;
      creep_from_ = {in.pose.x_m, in.pose.y_m};
      creep_limit_m_ = range + 0.15;
    } else {
      const double w = std::clamp(config_.heading_gain_per_s * bearing, -config_.turn_rate_rad_s, config_.turn_rate_rad_s);
      return {State::adjust_to_ball, {0.0, 0.0, w}, head};
    }
  }
  if (std::hypot(in.pose.x_m - creep_from_[0], in.pose.y_m - creep_from_[1]) > creep_limit_m_) {
    return {State::find_ball, {}, head};  // passed where it was without taking it
  }
  return {State::adjust_to_ball, drive_towards(in.pose, ball_, config_.approach_speed_m_s, config_.turn_rate_rad_s), head};
}

// SCAN FOR GOAL: turn towards the goal with the ball, slowly enough to keep it.
BallBlasterStrategy::Act BallBlasterStrategy::scan_for_goal(const StrategyInput& in) {
  const auto [range, bearing] = range_bearing(in.pose, aim_point());
  const HeadRequest head = look_at_floor(range, bearing);
  if (lost_for(in) >= kLostS) {
    ++counters_.balls_lost;
    return {State::find_ball, {}, head};
  }
  if (std::abs(bearing) < 0.35) return {State::adjust_to_goal, {}, head};
  return {State::scan_for_goal, {0.0, 0.0, std::copysign(config_.carry_turn_rate_rad_s, bearing)}, head};
}

// ADJUST TO GOAL: the last degrees, on the spot.
BallBlasterStrategy::Act BallBlasterStrategy::adjust_to_goal(const StrategyInput& in) {
  const auto [range, bearing] = range_bearing(in.pose, aim_point());
  const HeadRequest head = look_at_floor(range, bearing);
  if (lost_for(in) >= kLostS) {
    ++counters_.balls_lost;
    return {State::find_ball, {}, head};
  }
  if (std::abs(bearing) > 0.5) return {State::scan_for_goal, {}, head};
  if (std::abs(bearing) < kGoalAlignedRad) return {State::score, {}, head};
  const double w = std::clamp(config_.heading_gain_per_s * bearing, -0.5 * config_.carry_turn_rate_rad_s,
                              0.5 * config_.carry_turn_rate_rad_s);
  return {State::adjust_to_goal, {0.0, 0.0, w}, head};
}

// SCORE: drive into the goal. The ball leaving the roller at the goal line is a goal.
BallBlasterStrategy::Act BallBlasterStrategy::score(const StrategyInput& in) {
  const auto [range, bearing] = range_bearing(in.pose, aim_point());
  const HeadRequest head = look_at_floor(range, bearing);
  const auto& g = config_.attack_goal;
  const double to_line = std::cos(g.theta_rad) * (in.pose.x_m - g.x_m) + std::sin(g.theta_rad) * (in.pose.y_m - g.y_m);
  if (lost_for(in) >= kLostS) {
    if (to_line < kScoredWithinM) {
      ++counters_.goals_believed;
      return {State::goal_gesture, {}, head};
    }
    ++counters_.balls_lost;
    return {State::find_ball, {}, head};
  }
  // Turned off the goal: face it again on the spot, unless the planner turned it, to go
  // round something (the potential field plans the heading too, so only facing away is off).
  const bool detouring = avoiding_ || in.now < detour_until_ || recovery_ != Recovery::none;
  const double off_aim = config_.planner == BallBlasterConfig::Planner::potential_field ? kFieldOffAimRad : kOffAimRad;
  if (!detouring && std::abs(bearing) > off_aim) return {State::adjust_to_goal, {}, head};
  field_.set_gap({g.x_m, g.y_m}, config_.goal_width_m);
  return {State::score, plan(in, aim_point(), to_line, config_.cruise_speed_m_s, config_.carry_turn_rate_rad_s), head};
}

// GOAL GESTURE: back out of the goal, then turn round once, looking about.
BallBlasterStrategy::Act BallBlasterStrategy::goal_gesture(const StrategyInput& in) {
  const HeadRequest ahead{HeadRequest::Mode::look, 0.0, config_.search_tilt_rad};
  if (since(in, entered_at_) < config_.gesture_reverse_s) return {State::goal_gesture, {-0.2, 0.0, 0.0}, ahead};
  if (!spinning_) {
    spinning_ = true;
    spun_rad_ = 0.0;
    last_theta_ = in.pose.theta_rad;
  }
  spun_rad_ += std::abs(hal::wrap_angle(in.pose.theta_rad - last_theta_));
  last_theta_ = in.pose.theta_rad;
  if (spun_rad_ >= kGestureSpinRad) return {State::find_ball, {}, ahead};
  return {State::goal_gesture, {0.0, 0.0, config_.turn_rate_rad_s}, ahead};
}

hal::BodyTwist BallBlasterStrategy::plan(const StrategyInput& in, std::array<double, 2> target, double to_obstacle_m,
                                         double speed, double turn) {
  if (config_.planner == BallBlasterConfig::Planner::potential_field) {
    // A saddle before an obstacle between the robot and its target: the forces cancel and
    // the robot stops short. No progress for kNoProgressS: go round as after a stall.
    const double to_target = std::hypot(target[0] - in.pose.x_m, target[1] - in.pose.y_m);
    if (!progress_known_ || to_target < progress_best_m_ - kProgressM) {
      progress_known_ = true;
      progress_best_m_ = to_target;
      progress_since_ = in.now;
    } else if (since(in, progress_since_) > kNoProgressS && recovery_ == Recovery::none) {
      ++counters_.no_progress;
      progress_known_ = false;
      const bool again = have_contact_ && since(in, last_contact_time_) < kStallAgainS &&
                         std::hypot(in.pose.x_m - last_contact_[0], in.pose.y_m - last_contact_[1]) < kStallAgainM;
      last_side_ = again ? -last_side_ : (range_bearing(in.pose, target)[1] >= 0.0 ? 1.0 : -1.0);
      have_contact_ = true;
      last_contact_time_ = in.now;
      last_contact_ = {in.pose.x_m, in.pose.y_m};
      recovery_ = Recovery::turn;
      recovery_since_ = in.now;
      recovery_from_ = in.wheel_pose;
      recovery_turn_goal_rad_ = hal::wrap_angle(in.pose.theta_rad + last_side_ * config_.detour_turn_rad);
    }
    return field_.twist(in.pose, target, in.now, speed, turn);
  }
  hal::BodyTwist twist;
  if (avoid(in, to_obstacle_m, speed, turn, twist)) return twist;
  return drive_towards(in.pose, target, speed, turn);
}

bool BallBlasterStrategy::avoid(const StrategyInput& in, double target_m, double speed, double turn, hal::BodyTwist& out) {
  // Closer than the target, as the sonar (at the body's front) would see it.
  const bool blocked = in.sonar_m < config_.obstacle_m && in.sonar_m < target_m - config_.sonar_forward_m - 0.05;
  if (blocked) {
    if (!avoiding_) ++counters_.obstacle_stops;
    avoiding_ = true;
    out = {0.0, 0.0, turn};  // turn left until the way is clear
    return true;
  }
  if (avoiding_) {
    avoiding_ = false;
    detour_until_ = in.now + hal::from_seconds(0.25 / speed);  // then 25 cm past it
  }
  if (in.now < detour_until_) {
    out = {speed, 0.0, 0.0};
    return true;
  }
  return false;
}

// What stopped the body touched its front: there, when the wheels began to turn in vain
// (the pose then: the filter has not yet taken back the travel the wheels claimed since).
void BallBlasterStrategy::on_stall(const StrategyInput& in) {
  ++counters_.stalls;
  const hal::Pose2 at = pose_at(stall_.last().from);
  const double r = config_.field.body_radius_m;
  const std::array<double, 2> contact = {at.x_m + r * std::cos(at.theta_rad), at.y_m + r * std::sin(at.theta_rad)};
  field_.add_contact(in.now, contact);
  if (!config_.stall_recovery) return;
  recovery_ = Recovery::back_off;
  recovery_since_ = in.now;
  recovery_from_ = in.wheel_pose;
  // Past it on the side of where the robot is going. Which side the obstacle is on, the
  // robot cannot tell; stopped again at the same place soon after, it tries the other.
  std::array<double, 2> target{0.0, 0.0};
  if (ball_held_) {
    target = aim_point();
  } else if (ball_known_) {
    target = ball_;
  }
  double side = range_bearing(in.pose, target)[1] >= 0.0 ? 1.0 : -1.0;
  const bool again = have_contact_ && since(in, last_contact_time_) < kStallAgainS &&
                     std::hypot(contact[0] - last_contact_[0], contact[1] - last_contact_[1]) < kStallAgainM;
  if (again) side = -last_side_;
  last_side_ = side;
  have_contact_ = true;
  last_contact_ = contact;
  last_contact_time_ = in.now;
  recovery_turn_goal_rad_ = hal::wrap_angle(in.pose.theta_rad + side * config_.detour_turn_rad);
}

// Each phase ends when done, or after the time it would take and a second more.
bool BallBlasterStrategy::recover(const StrategyInput& in, hal::BodyTwist& out) {
  const auto next = [&](Recovery r) {
    recovery_ = r;
    recovery_since_ = in.now;
    recovery_from_ = in.wheel_pose;
    if (r == Recovery::none) progress_known_ = false;  // the detour's time is no lack of progress
  };
  const auto moved = [&] {
    return std::hypot(in.wheel_pose.x_m - recovery_from_.x_m, in.wheel_pose.y_m - recovery_from_.y_m);
  };
  const double turn = ball_held_ ? config_.carry_turn_rate_rad_s : config_.turn_rate_rad_s;
  if (recovery_ == Recovery::back_off) {
    if (moved() < config_.back_off_m && since(in, recovery_since_) < config_.back_off_m / config_.back_off_speed_m_s + 1.0) {
      out = {-config_.back_off_speed_m_s, 0.0, 0.0};
      return true;
    }
    // The potential field goes round the contact it now remembers.
    next(config_.planner == BallBlasterConfig::Planner::straight ? Recovery::turn : Recovery::none);
  }
  if (recovery_ == Recovery::turn) {
    const double error = hal::wrap_angle(recovery_turn_goal_rad_ - in.pose.theta_rad);
    if (std::abs(error) > 0.1 && since(in, recovery_since_) < 3.0) {
      out = {0.0, 0.0, std::clamp(config_.heading_gain_per_s * error, -turn, turn)};
      return true;
    }
    next(Recovery::detour);
  }
  if (recovery_ == Recovery::detour) {
    const double speed = config_.cruise_speed_m_s;
    if (moved() < config_.detour_m && since(in, recovery_since_) < config_.detour_m / speed + 1.0 &&
        in.sonar_m >= config_.obstacle_m) {
      out = {speed, 0.0, 0.0};
      return true;
    }
    next(Recovery::none);
  }
  return false;
}

void BallBlasterStrategy::remember_pose(const StrategyInput& in) {
  pose_times_[pose_next_] = in.now;
  poses_[pose_next_] = in.pose;
  pose_next_ = (pose_next_ + 1) % kPoses;
  pose_count_ = std::min(pose_count_ + 1, kPoses);
}

// The pose of the newest cycle at or before `t` (the oldest kept, if `t` is older).
hal::Pose2 BallBlasterStrategy::pose_at(hal::Timestamp t) const {
  hal::Pose2 best = poses_[(pose_next_ + kPoses - 1) % kPoses];
  for (std::size_t k = 1; k <= pose_count_; ++k) {
    const std::size_t i = (pose_next_ + kPoses - k) % kPoses;
    best = poses_[i];
    if (pose_times_[i] <= t) break;
  }
  return best;
}

// A new frame's ball, placed on the field from the pose when the frame was exposed.
void BallBlasterStrategy::take_ball_percept(const StrategyInput& in) {
  if (in.ball.frame == last_frame_) return;
  last_frame_ = in.ball.frame;
  if (!in.ball.seen) return;
  const hal::Pose2 at = pose_at(in.ball.capture_time);
  const double heading = at.theta_rad + in.ball.bearing_rad;
  ball_ = {at.x_m + in.ball.distance_m * std::cos(heading), at.y_m + in.ball.distance_m * std::sin(heading)};
  ball_seen_at_ = in.ball.capture_time;
  ball_known_ = true;
}

double BallBlasterStrategy::since(const StrategyInput& in, hal::Timestamp t) const { return hal::to_seconds(in.now - t); }

double BallBlasterStrategy::held_for(const StrategyInput& in) const { return ball_held_ ? since(in, held_changed_at_) : 0.0; }
double BallBlasterStrategy::lost_for(const StrategyInput& in) const { return ball_held_ ? 0.0 : since(in, held_changed_at_); }

bool BallBlasterStrategy::ball_fresh(const StrategyInput& in) const {
  return ball_known_ && since(in, ball_seen_at_) < config_.ball_lost_after_s;
}

std::array<double, 2> BallBlasterStrategy::range_bearing(const hal::Pose2& pose, std::array<double, 2> point) const {
  const double dx = point[0] - pose.x_m, dy = point[1] - pose.y_m;
  return {std::hypot(dx, dy), hal::wrap_angle(std::atan2(dy, dx) - pose.theta_rad)};
}

// The head's angles that put a point of the floor at the middle of the frame.
HeadRequest BallBlasterStrategy::look_at_floor(double range_m, double bearing_rad) const {
  const double ahead = std::max(range_m - config_.camera_forward_m, 0.05);
  const double tilt = std::clamp(-std::atan2(config_.camera_height_m, ahead), config_.head_tilt_min_rad, 0.0);
  const double pan = std::clamp(bearing_rad, -config_.head_pan_limit_rad, config_.head_pan_limit_rad);
  return {HeadRequest::Mode::look, pan, tilt};
}

// Turn towards the point at a rate proportional to the heading error, and drive on at a
// speed that falls with it (none beyond 90 degrees: turn on the spot first).
hal::BodyTwist BallBlasterStrategy::drive_towards(const hal::Pose2& pose, std::array<double, 2> point, double speed,
                                                  double max_turn) const {
  const double bearing = range_bearing(pose, point)[1];
  const double w = std::clamp(config_.heading_gain_per_s * bearing, -max_turn, max_turn);
  const double c = std::max(0.0, std::cos(bearing));
  return {speed * c * c, 0.0, w};
}

// Halfway into the goal, between its posts.
std::array<double, 2> BallBlasterStrategy::aim_point() const {
  const auto& g = config_.attack_goal;
  const double back = config_.goal_depth_m / 2.0;
  return {g.x_m - back * std::cos(g.theta_rad), g.y_m - back * std::sin(g.theta_rad)};
}

}  // namespace touchline::behaviour
