#include "touchline/control/wheel_controller.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace touchline::control {

WheelController::WheelController(WheelControllerConfig config, MotorOutput& motor, WheelEncoder& encoder)
    : config_(config), motor_(motor), encoder_(encoder), pid_(config.gains) {
  if (!(config_.counts_per_rev > 0.0)) throw std::invalid_argument("wheel controller: counts_per_rev must be positive");
  if (!(config_.speed_filter_s >= 0.0)) throw std::invalid_argument("wheel controller: speed_filter_s must be >= 0");
}

void WheelController::reset() {
  pid_.reset();
  speed_rad_s_ = 0.0;
  duty_ = 0.0;
  have_last_ = false;
}

hal::Result<void> WheelController::stop() {
  reset();
  return motor_.set_duty(0.0);
}

hal::Result<void> WheelController::update(hal::Timestamp now) {
  auto counted = encoder_.count();
  if (!counted) {
    (void)stop();  // no measurement, no control: a runaway wheel is worse than a stopped one
    return counted.error();
  }
  const std::int64_t count = *counted;
  if (!have_last_) {
    count_ = count;
    last_ = now;
    have_last_ = true;
    return motor_.set_duty(duty_);
  }
  const double dt = hal::to_seconds(now - last_);
  if (!(dt > 0.0)) return hal::ok();  // the same instant twice: nothing new to say
  const double rad_per_count = 2.0 * std::numbers::pi / config_.counts_per_rev;
  const double raw = static_cast<double>(count - count_) * rad_per_count / dt;
  const double a = config_.speed_filter_s > 0.0 ? dt / (config_.speed_filter_s + dt) : 1.0;
  speed_rad_s_ += a * (raw - speed_rad_s_);
  count_ = count;
  last_ = now;
  duty_ = pid_.update(target_rad_s_, speed_rad_s_, dt);
  return motor_.set_duty(duty_);
}

}  // namespace touchline::control
