#include "touchline/control/path_follower.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace touchline::control {

namespace {
// Leaving a stop, a differential drive turns in place until the goal is this close to
// straight ahead, then drives (pure pursuit takes up the rest).
constexpr double kDepartToleranceRad = 0.15;
// Turning in place, no slower than this: the last degree would otherwise take long.
constexpr double kMinTurnRateRadS = 0.1;
// The approach to a stop: no faster than the distance left over this time (the tail of
// the braking curve, which sqrt(2 a d) alone makes too steep for the motors' lag), and no
// slower than the creep speed, so that the last centimetres do not take forever.
constexpr double kApproachTimeS = 0.25;
constexpr double kCreepSpeedMS = 0.02;

struct Segment {
  double ax, ay, dx, dy, length;
};
Segment segment(const std::vector<Waypoint>& wp, std::size_t i) {
  const auto& a = wp[i];
  const auto& b = wp[(i + 1) % wp.size()];
  const double dx = b.x_m - a.x_m;
  const double dy = b.y_m - a.y_m;
  return {a.x_m, a.y_m, dx, dy, std::hypot(dx, dy)};
}
}  // namespace

struct PathFollower::Aim {
  double lx = 0.0, ly = 0.0;  // the goal point in the robot's frame
  double to_stop = std::numeric_limits<double>::infinity();  // along the route to the next stop
  bool arrived = false;       // at (or past) the stop that ends the current segment
};

PathFollower::PathFollower(PathFollowerConfig config)
    : config_(std::move(config)), kinematics_(hal::WheelKinematics::checked(config_.wheels, "path follower")) {
  if (!(config_.wheels.max_wheel_speed_rad_s > 0.0)) {
    throw std::invalid_argument("path follower: the maximum wheel speed must be positive");
  }
  const auto& wp = config_.route.waypoints;
  if (wp.size() < 2) throw std::invalid_argument("path follower: a path needs two waypoints or more");
  if (!(config_.lookahead_m > 0.0) || !(config_.cruise_speed_m_s > 0.0)) {
    throw std::invalid_argument("path follower: lookahead and cruise speed must be positive");
  }
  if (!(config_.stop_decel_m_s2 > 0.0) || !(config_.stop_tolerance_m > 0.0) ||
      !(config_.heading_tolerance_rad > 0.0) || !(config_.max_turn_rate_rad_s > 0.0)) {
    throw std::invalid_argument("path follower: the stop's deceleration, tolerances and turn rate must be positive");
  }
  double length = 0.0;
  for (std::size_t i = 0; i < wp.size(); ++i) {
    if (!(wp[i].stop_s >= 0.0) || !std::isfinite(wp[i].stop_s)) {
      throw std::invalid_argument("path follower: waypoint " + std::to_string(i + 1) + " has a negative stop time");
    }
    if (i < segments()) length += segment(wp, i).length;
  }
  if (!(length > 0.0)) throw std::invalid_argument("path follower: the path has no length (all its waypoints coincide)");
}

std::size_t PathFollower::segments() const {
  const auto n = config_.route.waypoints.size();
  return config_.route.loop ? n : n - 1;
}

bool PathFollower::stop_at_end(std::size_t i) const {
  const auto& wp = config_.route.waypoints;
  const std::size_t end = (i + 1) % wp.size();
  return wp[end].is_stop() || (!config_.route.loop && end == wp.size() - 1);
}

PathFollower::Aim PathFollower::aim(const hal::Pose2& pose) {
  const auto& wp = config_.route.waypoints;
  Aim out;
  // Move on to the next segment once the robot's projection passes the current one's end,
  // unless that end is a stop: that is the arrival.
  double along = 0.0;  // metres along the current segment
  for (std::size_t guard = 0; guard <= segments(); ++guard) {
    const Segment seg = segment(wp, target_);
    const double t = seg.length > 0.0
                         ? ((pose.x_m - seg.ax) * seg.dx + (pose.y_m - seg.ay) * seg.dy) / (seg.length * seg.length)
                         : 1.0;
    if (t < 1.0) {
      along = std::max(t, 0.0) * seg.length;
      break;
    }
    if (stop_at_end(target_)) {
      out.arrived = true;
      return out;
    }
    target_ = (target_ + 1) % wp.size();
    if (target_ == 0) ++laps_;
  }
  // The goal: the point `lookahead_m` further along the route than the robot's projection,
  // on the line through a stop beyond it when the stop comes first.
  double remaining = along + config_.lookahead_m;
  std::size_t i = target_;
  Segment seg = segment(wp, i);
  for (std::size_t guard = 0; guard < segments() && remaining > seg.length && !stop_at_end(i); ++guard) {
    remaining -= seg.length;
    i = (i + 1) % wp.size();
    seg = segment(wp, i);
  }
  const double f = seg.length > 0.0 ? (stop_at_end(i) ? remaining / seg.length : std::min(remaining / seg.length, 1.0))
                                    : 0.0;
  const double gx = seg.ax + f * seg.dx;
  const double gy = seg.ay + f * seg.dy;
  // What is left to the next stop, along the route.
  double d = segment(wp, target_).length - along;
  for (std::size_t j = target_, guard = 0; guard < segments(); ++guard) {
    if (stop_at_end(j)) {
      out.to_stop = d;
      break;
    }
    j = (j + 1) % wp.size();
    d += segment(wp, j).length;
  }
  out.arrived = out.to_stop <= config_.stop_tolerance_m;

  // The goal in the robot's frame.
  const double dx = gx - pose.x_m;
  const double dy = gy - pose.y_m;
  const double c = std::cos(pose.theta_rad);
  const double s = std::sin(pose.theta_rad);
  out.lx = c * dx + s * dy;
  out.ly = -s * dx + c * dy;
  return out;
}

hal::WheelSpeeds PathFollower::update(const hal::Pose2& pose, hal::Timestamp now) {
  const auto& wp = config_.route.waypoints;
  if (!started_) {
    started_ = true;
    // Starting on a stop (within the lookahead of it): it is made first.
    if (wp[0].is_stop() && std::hypot(pose.x_m - wp[0].x_m, pose.y_m - wp[0].y_m) <= config_.lookahead_m) {
      start_stop_ = true;
      begin_stop(0, now);
    }
  }
  // A phase may end at once (a stop reached, a heading already held, a zero stop time):
  // the next one acts in the same update. Each pass moves on by a waypoint at least.
  for (std::size_t pass = 0; pass <= 3 * wp.size() + 3; ++pass) {
    switch (phase_) {
      case FollowerPhase::driving: {
        const Aim a = aim(pose);
        if (a.arrived) {
          begin_stop((target_ + 1) % wp.size(), now);
          continue;
        }
        double v = config_.cruise_speed_m_s;
        if (std::isfinite(a.to_stop)) {
          const double braking = std::min(std::sqrt(2.0 * config_.stop_decel_m_s2 * a.to_stop), a.to_stop / kApproachTimeS);
          v = std::min(v, std::max(braking, kCreepSpeedMS));
        }
        const double lx = a.lx, ly = a.ly;
        if (kinematics_.holonomic()) {
          // Straight at the goal, turning toward the direction of travel meanwhile.
          const double d = std::max(std::hypot(lx, ly), 1e-9);
          const double heading_error = std::atan2(ly, lx);
          twist_ = {v * lx / d, v * ly / d, config_.turn_gain_per_s * heading_error};
        } else {
          // Pure pursuit curvature = 2 y / d^2; a goal behind the robot: turn toward it on
          // the tightest arc (a radius of an eighth of the wheel base).
          const double d2 = std::max(lx * lx + ly * ly, 1e-9);
          double curvature = 2.0 * ly / d2;
          const double tightest = 8.0 / config_.wheels.wheel_base_m;
          if (lx < 0.0) curvature = std::copysign(tightest, ly == 0.0 ? 1.0 : ly);
          curvature = std::clamp(curvature, -tightest, tightest);
          twist_ = {v, 0.0, v * curvature};
        }
        return kinematics_.limited_wheel_speeds(twist_);
      }
      case FollowerPhase::turning: {
        const double e = hal::wrap_angle(*stop_heading_ - pose.theta_rad);
        if (std::abs(e) <= config_.heading_tolerance_rad) {
          begin_hold(now);
          continue;
        }
        return turn_in_place(e);
      }
      case FollowerPhase::holding: {
        const double stop_s = wp[stop_waypoint_].stop_s;
        const double held = hal::to_seconds(now - hold_start_);
        if (held >= stop_s) {
          leave_stop();
          continue;
        }
        settled_ = held >= 0.5 * stop_s;
        twist_ = {};
        return kinematics_.limited_wheel_speeds(twist_);
      }
      case FollowerPhase::departing: {
        const Aim a = aim(pose);
        const double e = std::atan2(a.ly, a.lx);
        if (a.arrived || std::abs(e) <= kDepartToleranceRad) {
          phase_ = FollowerPhase::driving;
          continue;
        }
        return turn_in_place(e);
      }
      case FollowerPhase::finished:
        twist_ = {};
        return kinematics_.limited_wheel_speeds(twist_);
    }
  }
  // Only a route of stops on one spot gets here: stand still.
  twist_ = {};
  return kinematics_.limited_wheel_speeds(twist_);
}

hal::WheelSpeeds PathFollower::turn_in_place(double heading_error) {
  const double rate = std::clamp(config_.turn_gain_per_s * heading_error, -config_.max_turn_rate_rad_s,
                                 config_.max_turn_rate_rad_s);
  twist_ = {0.0, 0.0, std::copysign(std::max(std::abs(rate), kMinTurnRateRadS), heading_error)};
  return kinematics_.limited_wheel_speeds(twist_);
}

void PathFollower::begin_stop(std::size_t waypoint, hal::Timestamp now) {
  ++stops_made_;
  stop_waypoint_ = waypoint;
  settled_ = false;
  stop_heading_ = config_.route.waypoints[waypoint].heading_rad;
  if (stop_heading_) {
    phase_ = FollowerPhase::turning;
  } else {
    begin_hold(now);
  }
}

void PathFollower::begin_hold(hal::Timestamp now) {
  phase_ = FollowerPhase::holding;
  hold_start_ = now;
}

bool PathFollower::turn_at_stop(double heading_rad) {
  if (phase_ != FollowerPhase::turning && phase_ != FollowerPhase::holding) return false;
  stop_heading_ = hal::wrap_angle(heading_rad);
  settled_ = false;
  phase_ = FollowerPhase::turning;
  return true;
}

void PathFollower::leave_stop() {
  settled_ = false;
  stop_heading_.reset();
  const auto n = config_.route.waypoints.size();
  if (start_stop_) {
    start_stop_ = false;  // the first segment starts here
  } else if (!config_.route.loop && stop_waypoint_ == n - 1) {
    phase_ = FollowerPhase::finished;
    ++laps_;  // an open route driven once is one lap
    return;
  } else {
    target_ = (target_ + 1) % n;
    if (target_ == 0) ++laps_;
  }
  phase_ = kinematics_.holonomic() ? FollowerPhase::driving : FollowerPhase::departing;
}

}  // namespace touchline::control
