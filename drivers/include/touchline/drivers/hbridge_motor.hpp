#pragma once
// A DC motor on an H-bridge with a PWM speed input and a direction input (the usual
// small-robot bridges: a DRV8833 in phase/enable mode, an L298N with one IN tied
// through an inverter, a Cytron MD10C): the duty's magnitude goes to a Linux PWM channel,
// its sign to a GPIO line. On a reversal the PWM drops to zero before the direction
// line changes, so the bridge never drives the motor against itself at full duty.

#include <optional>
#include <string>

#include "touchline/hal/motor.hpp"
#include "touchline/drivers/gpio.hpp"
#include "touchline/drivers/sysfs_pwm.hpp"

namespace touchline::drivers {

struct HBridgeConfig {
  SysfsPwmConfig pwm;
  GpioLineSpec direction;  // active: reverse
  bool invert = false;     // the motor is wired the other way round: positive duty reverses
  GpioBackend* gpio = nullptr;  // nullptr: libgpiod; tests pass a fake
};

class HBridgeMotor final : public hal::MotorOutput {
 public:
  explicit HBridgeMotor(HBridgeConfig config) : config_(std::move(config)) {}
  hal::Result<void> open() override;
  void close() override;
  hal::Result<void> set_duty(double duty) override;
  std::string describe() const override;

 private:
  HBridgeConfig config_;
  std::optional<SysfsPwm> pwm_;
  std::optional<GpioOutput> direction_;
  bool reverse_ = false;
};

}  // namespace touchline::drivers
