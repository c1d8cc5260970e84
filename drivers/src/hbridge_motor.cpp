#include "touchline/drivers/hbridge_motor.hpp"

#include <cmath>

namespace touchline::drivers {

hal::Result<void> HBridgeMotor::open() {
  close();
  auto pwm = SysfsPwm::open(config_.pwm);
  if (!pwm) return pwm.error();
  auto direction = GpioOutput::open(config_.direction, false,
                                    config_.gpio ? *config_.gpio : libgpiod_backend());
  if (!direction) return direction.error();
  pwm_.emplace(std::move(*pwm));
  direction_.emplace(std::move(*direction));
  reverse_ = false;
  return {};
}

void HBridgeMotor::close() {
  if (pwm_) (void)pwm_->set_fraction(0.0);
  pwm_.reset();  // zero duty and disabled
  direction_.reset();
}

hal::Result<void> HBridgeMotor::set_duty(double duty) {
  if (!pwm_ || !direction_) return hal::Error(hal::ErrorCode::invalid_argument, describe(), "not open");
  if (!std::isfinite(duty)) duty = 0.0;
  const bool reverse = (duty < 0.0) != config_.invert;
  if (reverse != reverse_ && duty != 0.0) {
    if (auto r = pwm_->set_fraction(0.0); !r) return r;
    if (auto r = direction_->set(reverse); !r) return r;
    reverse_ = reverse;
  }
  return pwm_->set_fraction(std::abs(duty));
}

std::string HBridgeMotor::describe() const {
  return "H-bridge (PWM pwmchip" + std::to_string(config_.pwm.chip) + "/pwm" + std::to_string(config_.pwm.channel) +
         ", direction " + config_.direction.chip + " line " + config_.direction.line + ")";
}

}  // namespace touchline::drivers
