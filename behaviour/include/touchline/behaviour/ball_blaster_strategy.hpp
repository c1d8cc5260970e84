#pragma once
// The Ball Blaster's strategy (paper 004, section 3.1): a state machine that finds the
// ball, drives to it, takes it in the roller, turns to the goal and scores.
//
//   START           drive forward towards the middle of the field
//   FIND BALL       look for the ball: the head looks left, ahead and right, still at each
//                   (a moving camera smears the ball), then the body turns on the spot;
//                   round once and more without it (another robot may hide it), the
//                   robot drives to another quarter of the field and looks again
//   GO TO BALL      drive to the ball, the head following it
//   ADJUST TO BALL  turn on the spot to face it, then creep on until the roller holds it
//   SCAN FOR GOAL   turn, slowly enough to keep the ball, towards the goal
//   ADJUST TO GOAL  the last degrees of heading, on the spot
//   SCORE           drive into the goal
//   GOAL GESTURE    back out of the goal and turn round once
//
// The report's robot looked for the goal with its camera; with localization the goal's
// direction is known from the pose (its "advanced strategy", 3.2), and the head looks at
// the goal meanwhile, so that its corners keep the pose good. Each state's step returns
// the state to run next, as the report's state manager does.
//
// It sees the robot only through its inputs (the pose the robot acts on, the camera's
// newest ball, the ball sensors, the sonar) and answers with a body twist and a request
// for the head. Allocation-free; one call per cycle of the strategy task.

#include <array>
#include <cstdint>
#include <limits>
#include <string_view>

#include "touchline/hal/geometry.hpp"
#include "touchline/hal/kinematics.hpp"
#include "touchline/hal/time.hpp"
#include "touchline/behaviour/head_request.hpp"
#include "touchline/behaviour/potential_field.hpp"
#include "touchline/behaviour/stall_detector.hpp"

namespace touchline::behaviour {

enum class BallBlasterState : std::uint8_t {
  start,
  find_ball,
  go_to_ball,
  adjust_to_ball,
  scan_for_goal,
  adjust_to_goal,
  score,
  goal_gesture,
};
inline constexpr std::size_t kBallBlasterStates = 8;
std::string_view to_string(BallBlasterState s);

// The camera's newest ball, in the robot's frame when the frame was exposed.
struct BallPercept {
  std::uint64_t frame = 0;  // changes with every processed frame, seen or not
  bool seen = false;        // on the floor, with a distance
  hal::Timestamp capture_time;
  double bearing_rad = 0.0;  // from the robot's centre, left positive
  double distance_m = 0.0;
};

struct StrategyInput {
  hal::Timestamp now;
  hal::Pose2 pose;  // the pose the robot acts on, now
  hal::Pose2 wheel_pose;  // the wheels' own dead reckoning, uncorrected: for the stall detector
  BallPercept ball;
  bool ball_held = false;  // the ball sensors across the roller
  // Free distance ahead: infinity for no echo, StallDetector::kTooNear (0) for an echo
  // inside the sonar's minimum range (something against the front).
  double sonar_m = std::numeric_limits<double>::infinity();
  double head_pan_rad = 0.0;  // the head as last read
  bool head_moving = false;
};

struct StrategyOutput {
  hal::BodyTwist twist;
  HeadRequest head;
  BallBlasterState state = BallBlasterState::start;
};

struct BallBlasterConfig {
  hal::Pose2 attack_goal;  // the middle of the goal line, theta: from the goal into the field
  double goal_depth_m = 0.1;
  double goal_width_m = 0.5;
  // How GO TO BALL and SCORE drive: straight at the target, the sonar stopping and
  // turning the robot when something is in the way (the report's simple strategy), or
  // down a potential field of the walls and the sonar's echoes (its advanced one, 3.2).
  enum class Planner : std::uint8_t { straight, potential_field };
  Planner planner = Planner::straight;
  PotentialFieldConfig field;  // its size is the field's
  double field_length_m = 0.0;
  double field_width_m = 0.0;
  double camera_height_m = 0.15;    // for the tilt that looks at a point on the floor
  double camera_forward_m = 0.05;
  double head_pan_limit_rad = 1.7;  // |pan| the head may be asked for
  double head_tilt_min_rad = -0.7;
  double search_tilt_rad = -0.26;   // FIND BALL's tilt: the floor from about 20 cm to the far wall
  double cruise_speed_m_s = 0.3;
  double approach_speed_m_s = 0.12;  // ADJUST TO BALL's creep into the roller
  double turn_rate_rad_s = 2.5;      // on the spot, without the ball
  double carry_turn_rate_rad_s = 1.2;  // with it, below the roller's limit
  double heading_gain_per_s = 3.0;   // turn rate per radian of heading error
  double adjust_tolerance_rad = 0.09;  // about 5 degrees
  double adjust_distance_m = 0.35;   // GO TO BALL hands over to ADJUST TO BALL
  double look_hold_s = 0.25;         // FIND BALL: still at each head angle
  double ball_lost_after_s = 2.5;    // a ball not seen for longer is looked for again
  double obstacle_m = 0.15;          // the sonar's distance that stops the robot
  double sonar_forward_m = 0.1;      // the sonar ahead of the robot's centre
  double state_timeout_s = 12.0;     // any state but FIND BALL: give up and look for the ball
  double gesture_reverse_s = 1.0;
  // A stall (the wheels turn, the sonar's view does not come nearer): the robot backs off
  // `back_off_m`; the straight planner then turns `detour_turn_rad` to the target's side
  // and runs `detour_m` past (as the potential field does when it comes no nearer its
  // target for 3 s: a saddle before an obstacle); the potential field remembers where it was stopped. The
  // detector's walls are the caller's to give (set_rectangle_walls, or the board's, the
  // goals' recesses included).
  StallDetectorConfig stall;
  bool stall_recovery = true;  // false: detected and counted only
  double back_off_m = 0.2;
  double back_off_speed_m_s = 0.15;
  double detour_turn_rad = 1.0;
  double detour_m = 0.25;
};

// Entries and time spent, per state.
struct StrategyCounters {
  std::array<std::uint64_t, kBallBlasterStates> entered{};
  std::array<double, kBallBlasterStates> seconds{};
  std::uint64_t balls_taken = 0;   // the roller took the ball
  std::uint64_t balls_lost = 0;    // it left the roller other than at the goal
  std::uint64_t goals_believed = 0;  // lost at the goal line: GOAL GESTURE
  std::uint64_t obstacle_stops = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t stalls = 0;        // the stall detector's, each followed by a back-off
  std::uint64_t no_progress = 0;   // the potential field came no nearer its target: a detour
};

class BallBlasterStrategy {
 public:
  // Throws std::invalid_argument for a field without size or non-positive speeds.
  explicit BallBlasterStrategy(const BallBlasterConfig& config);

  StrategyOutput step(const StrategyInput& in);

  BallBlasterState state() const { return state_; }
  const StrategyCounters& counters() const { return counters_; }
  // Where it believes the ball is (field frame), and whether it has seen it recently.
  std::array<double, 2> ball_estimate() const { return ball_; }
  // The stalls found (last(): the newest, for the filter to take its travel back).
  const StallDetector& stall_detector() const { return stall_; }
  bool recovering() const { return recovery_ != Recovery::none; }

 private:
  using State = BallBlasterState;
  struct Act {
    State next;
    hal::BodyTwist twist;
    HeadRequest head;
  };
  Act start(const StrategyInput& in);
  Act find_ball(const StrategyInput& in);
  Act go_to_ball(const StrategyInput& in);
  Act adjust_to_ball(const StrategyInput& in);
  Act scan_for_goal(const StrategyInput& in);
  Act adjust_to_goal(const StrategyInput& in);
  Act score(const StrategyInput& in);
  Act goal_gesture(const StrategyInput& in);

  void remember_pose(const StrategyInput& in);
  void take_ball_percept(const StrategyInput& in);
  hal::Pose2 pose_at(hal::Timestamp t) const;
  double since(const StrategyInput& in, hal::Timestamp t) const;
  bool ball_fresh(const StrategyInput& in) const;
  // How long the ball sensors have seen the ball without a break, or missed it.
  double held_for(const StrategyInput& in) const;
  double lost_for(const StrategyInput& in) const;
  // The ball (or any point) in the robot's frame: distance and bearing.
  std::array<double, 2> range_bearing(const hal::Pose2& pose, std::array<double, 2> point) const;
  HeadRequest look_at_floor(double range_m, double bearing_rad) const;
  hal::BodyTwist drive_towards(const hal::Pose2& pose, std::array<double, 2> point, double speed, double max_turn) const;
  std::array<double, 2> aim_point() const;
  // The obstacle rule: a twist that turns away from what the sonar sees closer than the
  // target, or runs on past it; false when the way is clear.
  bool avoid(const StrategyInput& in, double target_m, double speed, double turn, hal::BodyTwist& out);
  // Towards `target` by the planner; `to_obstacle_m`: how far the target's obstacle-free
  // distance is, for the straight planner's sonar rule.
  hal::BodyTwist plan(const StrategyInput& in, std::array<double, 2> target, double to_obstacle_m, double speed,
                      double turn);
  // A stall: remember where, and start backing off. recover() gives the back-off's twist
  // while it lasts.
  void on_stall(const StrategyInput& in);
  bool recover(const StrategyInput& in, hal::BodyTwist& out);

  BallBlasterConfig config_;
  PotentialField field_;
  State state_ = State::start;
  hal::Timestamp entered_at_{};
  hal::Timestamp last_step_{};
  bool started_ = false;
  StrategyCounters counters_;

  // The poses of the last cycles, to place a ball seen in a frame exposed a few cycles ago.
  static constexpr std::size_t kPoses = 32;
  std::array<hal::Timestamp, kPoses> pose_times_{};
  std::array<hal::Pose2, kPoses> poses_{};
  std::size_t pose_count_ = 0;
  std::size_t pose_next_ = 0;

  bool ball_held_ = false;
  hal::Timestamp held_changed_at_{};
  std::uint64_t last_frame_ = 0;
  std::array<double, 2> ball_{};  // field frame
  hal::Timestamp ball_seen_at_{};
  bool ball_known_ = false;

  // FIND BALL's search: the head's look index and since when it holds; the body's turn.
  std::size_t look_index_ = 0;
  hal::Timestamp look_since_{};
  double turn_goal_rad_ = 0.0;
  bool turning_ = false;
  double search_direction_ = 1.0;
  // ... and after a few turns without the ball, a drive to another part of the field.
  int search_turns_ = 0;
  bool relocating_ = false;
  std::array<double, 2> relocate_to_{};
  hal::Timestamp relocate_since_{};
  // ADJUST TO BALL: facing the ball yet, and where the creep started.
  bool facing_ = false;
  std::array<double, 2> creep_from_{};
  double creep_limit_m_ = 0.0;
  // After a stall: backing off, turning to one side, running past (straight planner).
  enum class Recovery : std::uint8_t { none, back_off, turn, detour };
  StallDetector stall_;
  Recovery recovery_ = Recovery::none;
  hal::Timestamp recovery_since_{};
  hal::Pose2 recovery_from_;  // the wheel pose where this phase began
  double recovery_turn_goal_rad_ = 0.0;
  double last_side_ = 1.0;  // the last detour's side, left positive
  bool have_contact_ = false;  // last_contact_ holds one
  // The potential field's progress: the nearest it came to its target, and since when.
  bool progress_known_ = false;
  double progress_best_m_ = 0.0;
  hal::Timestamp progress_since_{};
  std::array<double, 2> last_contact_{};
  hal::Timestamp last_contact_time_{};
  // Round an obstacle the sonar saw: turning away from it, then a short run past it.
  bool avoiding_ = false;
  hal::Timestamp detour_until_{};
  // GOAL GESTURE: the heading when the spin began and how far it has turned.
  bool spinning_ = false;
  double spun_rad_ = 0.0;
  double last_theta_ = 0.0;
};

}  // namespace touchline::behaviour
