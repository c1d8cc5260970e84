#include "touchline/control/step_test.hpp"

#include <cmath>
#include <stdexcept>

namespace touchline::control {

hal::Result<StepTrace> run_step_test(PidWheelDrive& drive, hal::Clock& clock, const StepTestConfig& config) {
  if (config.wheel >= drive.wheel_count()) throw std::invalid_argument("step test: no such wheel");
  if (!(std::abs(config.setpoint_rad_s) <= drive.geometry().max_wheel_speed_rad_s)) {
    throw std::invalid_argument("step test: the set point is beyond the drive's max_wheel_speed_rad_s");
  }
  if (config.period <= hal::Duration::zero() || !(config.duration_s > 0.0) || !(config.before_s >= 0.0)) {
    throw std::invalid_argument("step test: the period and duration must be positive");
  }
  StepTrace trace;
  const double period_s = hal::to_seconds(config.period);
  const auto before = static_cast<long>(std::lround(config.before_s / period_s));
  const auto after = static_cast<long>(std::lround(config.duration_s / period_s));
  trace.t_s.reserve(static_cast<std::size_t>(before + after + 1));
  trace.target_rad_s.reserve(trace.t_s.capacity());
  trace.speed_rad_s.reserve(trace.t_s.capacity());
  trace.duty.reserve(trace.t_s.capacity());

  if (auto r = drive.set_wheel_speeds({}); !r) return r.error();
  hal::Timestamp next = clock.now();
  const hal::Timestamp step_at = next + config.period * before;
  for (long i = -before; i <= after; ++i) {
    if (i == 0) {
      hal::WheelSpeeds s;
      s.rad_s[config.wheel] = config.setpoint_rad_s;
      if (auto r = drive.set_wheel_speeds(s); !r) return r.error();
    }
    clock.sleep_until(next);
    if (auto r = drive.run_loops(next); !r) return r.error();
    const auto& c = drive.controller(config.wheel);
    trace.t_s.push_back(hal::to_seconds(next - step_at));
    trace.target_rad_s.push_back(c.target_rad_s());
    trace.speed_rad_s.push_back(c.measured_rad_s());
    trace.duty.push_back(c.duty());
    trace.peak_duty = std::max(trace.peak_duty, std::abs(c.duty()));
    next += config.period;
  }
  (void)drive.set_wheel_speeds({});
  (void)drive.run_loops(next);  // the loop's next step heads for zero; the caller stops the drive

  const auto first = static_cast<std::size_t>(before);  // the step's sample
  const double start = trace.speed_rad_s[first > 0 ? first - 1 : 0];
  trace.metrics = measure_step(trace.t_s.data() + first, trace.speed_rad_s.data() + first,
                               static_cast<int>(trace.t_s.size() - first), first > 0 ? start : 0.0,
                               config.setpoint_rad_s);
  return trace;
}

}  // namespace touchline::control
