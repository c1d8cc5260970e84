#include "touchline/mocks/sim_pan_tilt.hpp"

#include <algorithm>
#include <cmath>

namespace touchline::mocks {

hal::Result<hal::ConfigureReport> SimPanTilt::on_configure() {
  if (!(limits_.pan_min_rad < limits_.pan_max_rad) || !(limits_.tilt_min_rad < limits_.tilt_max_rad) ||
      !(limits_.max_speed_rad_s > 0.0)) {
    return error(hal::ErrorCode::invalid_argument, "limits need min < max on both axes and a positive speed");
  }
  return hal::ConfigureReport::valid();
}

hal::Result<void> SimPanTilt::on_start() {
  state_ = {};
  state_.pan_rad = std::clamp(0.0, limits_.pan_min_rad, limits_.pan_max_rad);
  state_.tilt_rad = std::clamp(0.0, limits_.tilt_min_rad, limits_.tilt_max_rad);
  state_.commanded_pan_rad = state_.pan_rad;
  state_.commanded_tilt_rad = state_.tilt_rad;
  state_.stamp = clock_.now();
  speed_ = limits_.max_speed_rad_s;
  return hal::ok();
}

void SimPanTilt::advance(hal::Timestamp now) {
  const double dt = hal::to_seconds(now - state_.stamp);
  if (dt <= 0.0) return;
  const double max_step = speed_ * dt;
  auto move = [max_step](double& at, double goal) {
    const double d = goal - at;
    if (std::abs(d) <= max_step) {  // arrive exactly, not an ulp short
      at = goal;
      return std::abs(d);
    }
    const double step = std::copysign(max_step, d);
    at += step;
    return max_step;
  };
  const double moved = std::max(move(state_.pan_rad, state_.commanded_pan_rad),
                                move(state_.tilt_rad, state_.commanded_tilt_rad));
  state_.speed_rad_s = moved / dt;
  state_.moving = state_.pan_rad != state_.commanded_pan_rad || state_.tilt_rad != state_.commanded_tilt_rad;
  state_.stamp = now;
}

hal::Result<void> SimPanTilt::command(const hal::PanTiltCommand& goal) {
  if (auto active = require_active(); !active) return active;
  if (goal.pan_rad < limits_.pan_min_rad || goal.pan_rad > limits_.pan_max_rad || goal.tilt_rad < limits_.tilt_min_rad ||
      goal.tilt_rad > limits_.tilt_max_rad || goal.speed_rad_s < 0.0 || !std::isfinite(goal.pan_rad) ||
      !std::isfinite(goal.tilt_rad)) {
    return track(hal::Result<void>(hal::Error::format(hal::ErrorCode::invalid_argument, name(),
        "goal pan %.3f tilt %.3f rad (speed %.3f) outside the limits", goal.pan_rad, goal.tilt_rad, goal.speed_rad_s)));
  }
  advance(clock_.now());
  state_.commanded_pan_rad = goal.pan_rad;
  state_.commanded_tilt_rad = goal.tilt_rad;
  speed_ = goal.speed_rad_s == 0.0 ? limits_.max_speed_rad_s : std::min(goal.speed_rad_s, limits_.max_speed_rad_s);
  return track(hal::ok());
}

hal::Result<hal::PanTiltState> SimPanTilt::read_state(hal::Duration /*timeout: a simulated head answers at once*/) {
  if (auto active = require_active(); !active) return active.error();
  advance(clock_.now());
  return track(hal::Result<hal::PanTiltState>(state_));
}

}  // namespace touchline::mocks
