#pragma once
// The speed loop of one wheel: an encoder's counts become a measured speed, a VelocityPid
// turns the set point and that speed into a motor duty, and the duty goes to the motor.
// The motor and the encoder are HAL interfaces (hal/motor.hpp), so that the same loop
// drives a PWM H-bridge with a quadrature encoder on a robot and the simulated world's
// motor model in tests.
//
// update() runs in the executive's fast rate group: it allocates nothing and never waits;
// a motor or encoder fault is returned and leaves the wheel's duty at zero.

#include <cstdint>
#include <string>

#include "touchline/control/velocity_pid.hpp"
#include "touchline/hal/motor.hpp"
#include "touchline/hal/result.hpp"
#include "touchline/hal/time.hpp"

namespace touchline::control {

using hal::MotorOutput;
using hal::WheelEncoder;

struct WheelControllerConfig {
  PidGains gains;
  double counts_per_rev = 0.0;
  // Time constant of the low-pass on the speed measured from count differences; with few
  // counts per tick the raw difference is mostly quantisation.
  double speed_filter_s = 0.01;
};

class WheelController {
 public:
  // Throws std::invalid_argument for counts_per_rev <= 0 or a negative filter time.
  WheelController(WheelControllerConfig config, MotorOutput& motor, WheelEncoder& encoder);

  void set_target(double rad_s) { target_rad_s_ = rad_s; }
  // Forgets the speed history and the PID's state; the next update() measures afresh.
  void reset();
  // One loop step at `now`: measure, control, command. The first step after reset() only
  // latches the count (a speed needs two).
  hal::Result<void> update(hal::Timestamp now);
  // Duty 0 and the PID reset, for a stop or a fault.
  hal::Result<void> stop();

  double target_rad_s() const { return target_rad_s_; }
  double measured_rad_s() const { return speed_rad_s_; }
  double duty() const { return duty_; }
  std::int64_t count() const { return count_; }
  const VelocityPid& pid() const { return pid_; }

 private:
  WheelControllerConfig config_;
  MotorOutput& motor_;
  WheelEncoder& encoder_;
  VelocityPid pid_;
  double target_rad_s_ = 0.0;
  double speed_rad_s_ = 0.0;
  double duty_ = 0.0;
  std::int64_t count_ = 0;
  hal::Timestamp last_;
  bool have_last_ = false;
};

}  // namespace touchline::control
