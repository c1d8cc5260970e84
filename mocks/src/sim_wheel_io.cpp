#include "touchline/mocks/sim_wheel_io.hpp"

#include <cmath>
#include <numbers>

namespace touchline::mocks {

hal::Result<void> SimMotor::open() {
  if (wheel_ >= world_.config().robot.wheels.wheel_count) {
    return hal::Error::format(hal::ErrorCode::invalid_argument, "sim motor", "no wheel %zu on the simulated robot", wheel_);
  }
  world_.command_wheel_duty(clock_.now(), wheel_, 0.0);
  return {};
}

void SimMotor::close() {
  if (wheel_ < world_.config().robot.wheels.wheel_count) world_.command_wheel_duty(clock_.now(), wheel_, 0.0);
}

hal::Result<void> SimMotor::set_duty(double duty) {
  world_.command_wheel_duty(clock_.now(), wheel_, duty);
  return {};
}

std::string SimMotor::describe() const { return "simulated motor of wheel " + std::to_string(wheel_); }

hal::Result<void> SimWheelEncoder::open() {
  if (wheel_ >= world_.config().robot.wheels.wheel_count) {
    return hal::Error::format(hal::ErrorCode::invalid_argument, "sim encoder", "no wheel %zu on the simulated robot", wheel_);
  }
  zero_rad_ = world_.state_at(clock_.now()).wheel_angle_rad[wheel_];
  return {};
}

hal::Result<std::int64_t> SimWheelEncoder::count() {
  const double turned = world_.state_at(clock_.now()).wheel_angle_rad[wheel_] - zero_rad_;
  return static_cast<std::int64_t>(std::floor(turned * counts_per_rev_ / (2.0 * std::numbers::pi)));
}

std::string SimWheelEncoder::describe() const { return "simulated encoder of wheel " + std::to_string(wheel_); }

}  // namespace touchline::mocks
