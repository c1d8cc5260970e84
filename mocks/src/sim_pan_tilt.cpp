#include "touchline/mocks/sim_pan_tilt.hpp"

#include <algorithm>
#include <cmath>

namespace touchline::mocks {

SimPanTilt::SimPanTilt(std::string name, SimWorld& world, const hal::Clock& clock, hal::PanTiltLimits limits,
                       double resolution_rad)
    : PanTiltHead(std::move(name)), world_(world), clock_(clock), limits_(limits), resolution_rad_(resolution_rad) {}

hal::Result<hal::ConfigureReport> SimPanTilt::on_configure() {
  if (!(limits_.pan_min_rad < limits_.pan_max_rad) || !(limits_.tilt_min_rad < limits_.tilt_max_rad) ||
      !(limits_.max_speed_rad_s > 0.0) || !(resolution_rad_ >= 0.0)) {
    return error(hal::ErrorCode::invalid_argument, "limits need min < max on both axes and a positive speed");
  }
  return hal::ConfigureReport::valid();
}

hal::Result<void> SimPanTilt::on_start() {
  const double pan = std::clamp(0.0, limits_.pan_min_rad, limits_.pan_max_rad);
  const double tilt = std::clamp(0.0, limits_.tilt_min_rad, limits_.tilt_max_rad);
  world_.command_head(clock_.now(), pan, tilt, limits_.max_speed_rad_s);
  commanded_speed_ = limits_.max_speed_rad_s;
  last_ = {};
  last_.commanded_pan_rad = pan;
  last_.commanded_tilt_rad = tilt;
  return hal::ok();
}

double SimPanTilt::quantise(double rad) const {
  return resolution_rad_ > 0.0 ? std::round(rad / resolution_rad_) * resolution_rad_ : rad;
}

hal::Result<void> SimPanTilt::fault(hal::Timestamp now) {
  const auto start = world_.config().start;
  if (silent_.active(now, start)) return error(hal::ErrorCode::timeout, "no status packet from the servos");
  if (overload_.active(now, start)) {
    const auto w = world_.state_at(now);
    world_.command_head(now, w.head_pan_rad, w.head_tilt_rad, 0.0);  // torque off: it stays
    return error(hal::ErrorCode::device_fault, "servo reports overload");
  }
  return hal::ok();
}

hal::Result<void> SimPanTilt::command(const hal::PanTiltCommand& goal) {
  if (auto active = require_active(); !active) return active;
  if (auto f = fault(clock_.now()); !f) return track(f);
  if (!(goal.pan_rad >= limits_.pan_min_rad && goal.pan_rad <= limits_.pan_max_rad &&
        goal.tilt_rad >= limits_.tilt_min_rad && goal.tilt_rad <= limits_.tilt_max_rad && goal.speed_rad_s >= 0.0)) {
    return track(hal::Result<void>(hal::Error::format(hal::ErrorCode::invalid_argument, name(),
        "goal pan %.3f tilt %.3f rad (speed %.3f) outside the limits", goal.pan_rad, goal.tilt_rad, goal.speed_rad_s)));
  }
  const double speed = goal.speed_rad_s == 0.0 ? limits_.max_speed_rad_s : std::min(goal.speed_rad_s, limits_.max_speed_rad_s);
  world_.command_head(clock_.now(), goal.pan_rad, goal.tilt_rad, speed);
  commanded_speed_ = speed;
  last_.commanded_pan_rad = goal.pan_rad;
  last_.commanded_tilt_rad = goal.tilt_rad;
  return track(hal::ok());
}

hal::Result<hal::PanTiltState> SimPanTilt::read_state(hal::Duration /*timeout: a simulated head answers at once*/) {
  if (auto active = require_active(); !active) return active.error();
  const hal::Timestamp now = clock_.now();
  if (auto f = fault(now); !f) return track(hal::Result<hal::PanTiltState>(f.error()));
  const auto w = world_.state_at(now);
  hal::PanTiltState s = last_;
  s.pan_rad = quantise(w.head_pan_rad);
  s.tilt_rad = quantise(w.head_tilt_rad);
  s.moving = w.head_moving;
  s.speed_rad_s = s.moving ? commanded_speed_ : 0.0;  // as a servo reports its present speed
  s.stamp = now;
  last_ = s;
  return track(hal::Result<hal::PanTiltState>(s));
}

}  // namespace touchline::mocks
