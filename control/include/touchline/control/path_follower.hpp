#pragma once
// Pure pursuit along a route of waypoints (control/route.hpp): aim at the goal point
// `lookahead_m` further along the route than the robot's projection on it, at
// `cruise_speed_m_s`. A differential drive steers on the arc through the goal point; an
// omni base drives straight at it and turns, at the same time, to face the way it travels
// (so that a forward camera looks ahead). Either slows as a whole, keeping its direction,
// where a wheel would exceed its limit.
//
// At a stop the goal runs on past the waypoint along the last segment's direction (so the
// robot keeps steering onto the line through it) while the speed falls with the distance
// left, v <= sqrt(2 a d) and <= d / tau: it comes to rest on the waypoint, within
// `stop_tolerance_m` along the route, rather than sweeping past. There it turns in place
// to the stop's heading, if it has one, and stands still for the stop time. Leaving a stop,
// a differential drive first turns in place toward the way on. An open route ends with a
// stop on its last waypoint, and the robot holds there.

#include <cstddef>
#include <cstdint>
#include <optional>

#include "touchline/control/route.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/hal/kinematics.hpp"
#include "touchline/hal/time.hpp"
#include "touchline/hal/wheel_drive.hpp"

namespace touchline::control {

struct PathFollowerConfig {
  Route route;
  double lookahead_m = 0.3;
  double cruise_speed_m_s = 0.3;
  double turn_gain_per_s = 3.0;        // turn rate per radian of heading error
  double max_turn_rate_rad_s = 2.0;    // turning in place at a stop
  double stop_decel_m_s2 = 0.5;        // the approach to a stop
  double stop_tolerance_m = 0.005;     // arrived when this close to it along the route
  double heading_tolerance_rad = 0.0175;  // turned when this close to the stop's heading (1 degree)
  hal::WheelGeometry wheels;
};

enum class FollowerPhase {
  driving,    // along the route
  turning,    // at a stop, to its heading
  holding,    // at a stop, standing still for its time
  departing,  // a differential drive leaving a stop: turning toward the way on
  finished,   // an open route's end: holding on its last waypoint
};

class PathFollower {
 public:
  // Throws std::invalid_argument for fewer than two waypoints, a negative stop time or
  // non-positive geometry.
  explicit PathFollower(PathFollowerConfig config);

  // Wheel speeds for the robot at `pose` at time `now` (stop times run on it). Advances
  // along the route as the robot passes the end of each segment; allocation-free.
  hal::WheelSpeeds update(const hal::Pose2& pose, hal::Timestamp now);
  // The body velocity asked for by the last update.
  const hal::BodyTwist& last_twist() const { return twist_; }
  // The segment being followed: from waypoint i to waypoint i + 1 (closing a loop).
  std::size_t segment_index() const { return target_; }
  std::size_t laps() const { return laps_; }
  FollowerPhase phase() const { return phase_; }
  const Route& route() const { return config_.route; }
  bool finished() const { return phase_ == FollowerPhase::finished; }

  // Standing at a stop in the second half of its stop time: turned, still, and settled,
  // where a stop-and-locate robot takes its measurement.
  bool settled() const { return settled_; }
  // Stops begun so far (each arrival at a stop counts one: it numbers the visits), and
  // the waypoint of the latest.
  std::uint64_t stops_made() const { return stops_made_; }
  std::size_t stop_waypoint() const { return stop_waypoint_; }

  // At a stop (turning to its heading, or holding), turn in place to `heading_rad` instead,
  // and hold there for the whole stop time again: a sensor asked to look elsewhere (the
  // SanBot rule of turning toward a landmark candidate, paper 003 sec. 4.4). Until the
  // robot leaves the stop, this heading replaces the stop's. Returns false, doing
  // nothing, when the robot is not at a stop.
  bool turn_at_stop(double heading_rad);

 private:
  struct Aim;  // the goal point and what is left to the next stop
  Aim aim(const hal::Pose2& pose);
  hal::WheelSpeeds drive(const hal::Pose2& pose, hal::Timestamp now);
  hal::WheelSpeeds turn_in_place(double heading_error);
  void begin_stop(std::size_t waypoint, hal::Timestamp now);
  void begin_hold(hal::Timestamp now);
  void leave_stop();
  std::size_t segments() const;
  bool stop_at_end(std::size_t segment) const;

  PathFollowerConfig config_;
  hal::WheelKinematics kinematics_;
  hal::BodyTwist twist_;
  FollowerPhase phase_ = FollowerPhase::driving;
  bool started_ = false;
  bool start_stop_ = false;  // the stop being made is the first waypoint's, at the start
  std::size_t target_ = 0;
  std::size_t laps_ = 0;
  std::uint64_t stops_made_ = 0;
  std::size_t stop_waypoint_ = 0;
  hal::Timestamp hold_start_;
  bool settled_ = false;
  std::optional<double> stop_heading_;  // the stop's heading, or the one turn_at_stop asked
};

}  // namespace touchline::control
