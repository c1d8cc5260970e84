#include "wheel_loop_params.hpp"

namespace touchline::boards {

std::vector<ParamSpec> wheel_loop_params() {
  return {
      optional_number("kp", 0.05, 0.0, 100.0, "proportional gain, duty per rad/s of error"),
      optional_number("ki", 0.4, 0.0, 1000.0, "integral gain, duty per rad of accumulated error"),
      optional_number("kd", 0.0, 0.0, 10.0, "derivative gain on the measured speed, duty per rad/s^2"),
      optional_number("kff", 0.0, 0.0, 10.0, "feed-forward, duty per rad/s of set point (1 / the motor's free speed)"),
      optional_number("derivative_filter_s", 0.01, 0.0, 1.0, "time constant of the derivative's low-pass"),
      optional_number("speed_filter_s", 0.01, 0.0, 1.0, "time constant of the low-pass on the measured speed"),
      optional_number("max_duty", 1.0, 0.05, 1.0, "the largest duty the loop may command"),
      optional_string("anti_windup", "clamping", "how a saturated motor keeps the integrator from winding up",
                      {"clamping", "back_calculation", "none"}),
      optional_number("back_calculation_gain", 0.0, 0.0, 1000.0, "back-calculation gain, 1/s (0: ki / kp)"),
  };
}

control::WheelControllerConfig wheel_loop_config(const ParamSet& p, const hal::WheelGeometry& geometry) {
  control::WheelControllerConfig c;
  c.gains.kp = p.number("kp");
  c.gains.ki = p.number("ki");
  c.gains.kd = p.number("kd");
  c.gains.kff = p.number("kff");
  c.gains.derivative_filter_s = p.number("derivative_filter_s");
  c.gains.output_max = p.number("max_duty");
  c.gains.output_min = -c.gains.output_max;
  const std::string& aw = p.string("anti_windup");
  c.gains.anti_windup = aw == "none"       ? control::AntiWindup::none
                        : aw == "clamping" ? control::AntiWindup::clamping
                                           : control::AntiWindup::back_calculation;
  c.gains.back_calculation_gain = p.number("back_calculation_gain");
  c.speed_filter_s = p.number("speed_filter_s");
  c.counts_per_rev = geometry.counts_per_revolution;
  return c;
}

std::string wheel_name(const hal::WheelGeometry& geometry, std::size_t wheel) {
  if (geometry.base == hal::DriveBase::differential) return wheel == 0 ? "left" : "right";
  return "wheel" + std::to_string(wheel);
}

}  // namespace touchline::boards
