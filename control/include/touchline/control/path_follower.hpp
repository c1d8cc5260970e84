#pragma once
// Pure pursuit around a closed path of waypoints, for a differential drive: steer on
// the arc through the goal point `lookahead_m` further along the path than the robot's
// projection on it, at `cruise_speed_m_s`, slowing where the arc is tight so that no
// wheel exceeds its limit.

#include <cstddef>
#include <vector>

#include "touchline/hal/geometry.hpp"
#include "touchline/hal/wheel_drive.hpp"

namespace touchline::control {

struct PathFollowerConfig {
  std::vector<hal::Pose2> waypoints;  // theta unused; the path closes on itself
  double lookahead_m = 0.3;
  double cruise_speed_m_s = 0.3;
  double wheel_radius_m = 0.0;
  double wheel_base_m = 0.0;
  double max_wheel_speed_rad_s = 0.0;
};

class PathFollower {
 public:
  // Throws std::invalid_argument for fewer than two waypoints or non-positive geometry.
  explicit PathFollower(PathFollowerConfig config);

  // Wheel speeds (left, right) for the robot at `pose`. Advances along the path as the
  // robot passes the end of each segment; allocation-free.
  hal::WheelSpeeds update(const hal::Pose2& pose);
  // The segment being followed: from waypoint i to waypoint i + 1 (closing the loop).
  std::size_t segment_index() const { return target_; }
  std::size_t laps() const { return laps_; }

 private:
  PathFollowerConfig config_;
  std::size_t target_ = 0;
  std::size_t laps_ = 0;
};

}  // namespace touchline::control
