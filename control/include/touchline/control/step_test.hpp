#pragma once
// A step test of one wheel's speed loop, the tuning aid behind `touchline pid step`: the
// drive runs its loops at the given period, every wheel at rest, then the chosen wheel's
// set point jumps and the response is recorded and measured (rise time, overshoot,
// steady-state error, settling). The clock decides whether this is the simulated world
// in virtual time or a real robot: sleep_until() jumps or waits.
//
// Set-up-time code: it allocates the trace. The loops themselves are the drive's.

#include <cstddef>
#include <vector>

#include "touchline/control/pid_wheel_drive.hpp"
#include "touchline/control/velocity_pid.hpp"
#include "touchline/hal/clock.hpp"

namespace touchline::control {

struct StepTestConfig {
  std::size_t wheel = 0;
  double setpoint_rad_s = 0.0;
  double before_s = 0.1;      // at rest before the step, recorded from -before_s
  double duration_s = 1.0;    // after the step
  hal::Duration period = std::chrono::milliseconds(5);
};

struct StepTrace {
  std::vector<double> t_s;       // seconds from the step (negative before it)
  std::vector<double> target_rad_s;
  std::vector<double> speed_rad_s;  // what the loop measured
  std::vector<double> duty;
  StepMetrics metrics;
  double peak_duty = 0.0;          // the largest |duty|: 1 means the motor saturated
};

// Runs the test on an active drive. Returns the loop's error if a loop step fails (the
// drive has stopped its wheels by then). Throws std::invalid_argument for a wheel the
// drive does not have, a set point beyond its limit or a non-positive period or duration.
hal::Result<StepTrace> run_step_test(PidWheelDrive& drive, hal::Clock& clock, const StepTestConfig& config);

}  // namespace touchline::control
