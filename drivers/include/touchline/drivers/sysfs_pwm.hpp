#pragma once
// One channel of a Linux PWM chip through sysfs (/sys/class/pwm/pwmchipN/pwmM): the
// speed input of a motor's H-bridge. Opening exports the channel if nobody has, sets the
// period, a zero duty and the polarity, and enables it; closing sets a zero duty,
// disables it and unexports what it exported.
//
// set_fraction() runs in the control loop: one pwrite() of a few digits on a file kept
// open, formatted on the stack, no allocation.
//
// On a Raspberry Pi the PWM chip comes from a device-tree overlay (dtoverlay=pwm or
// pwm-2chan in config.txt); the chip's files belong to root until a udev rule gives them
// to a group (docs/wheel-control.md).

#include <cstdint>
#include <string>

#include "touchline/hal/result.hpp"
#include "touchline/hal/time.hpp"

namespace touchline::drivers {

struct SysfsPwmConfig {
  std::string root = "/sys/class/pwm";  // tests point this at a folder of their own
  int chip = 0;
  int channel = 0;
  std::int64_t period_ns = 50'000;       // 20 kHz: above hearing, within most H-bridges' limits
  bool inverted = false;                 // polarity "inversed": the bridge is on while the line is low
  hal::Duration export_wait = std::chrono::seconds(1);  // for the pwmM folder (and udev) after export
};

class SysfsPwm {
 public:
  static hal::Result<SysfsPwm> open(const SysfsPwmConfig& config);

  SysfsPwm(SysfsPwm&& other) noexcept;
  SysfsPwm& operator=(SysfsPwm&& other) noexcept;
  SysfsPwm(const SysfsPwm&) = delete;
  SysfsPwm& operator=(const SysfsPwm&) = delete;
  ~SysfsPwm();

  // The share of each period the output is active, 0..1 (clamped).
  hal::Result<void> set_fraction(double fraction);
  double fraction() const { return fraction_; }
  std::int64_t period_ns() const { return config_.period_ns; }
  // "pwmchip0/pwm1", for messages.
  const std::string& describe() const { return name_; }

 private:
  explicit SysfsPwm(SysfsPwmConfig config);
  void close();

  SysfsPwmConfig config_;
  std::string name_;
  int duty_fd_ = -1;
  bool exported_by_us_ = false;
  double fraction_ = 0.0;
};

}  // namespace touchline::drivers
