#pragma once
// The simulated compass: the true heading plus a fixed bias and white noise, sampled on
// the sensor's own grid of `rate_hz` (a read between samples returns the newest one).

#include <random>

#include "touchline/hal/clock.hpp"
#include "touchline/hal/compass.hpp"
#include "touchline/mocks/fault_window.hpp"
#include "touchline/mocks/sim_world.hpp"

namespace touchline::mocks {

struct SimCompassConfig {
  double bias_rad = 0.0;
  double noise_std_rad = 0.0;
  double rate_hz = 20.0;
  double drift_rad_per_s = 0.0;        // slow drift of the bias
  // Magnetic disturbance from the motors' current (the ERSOW paper's complaint): an error
  // of this size at full wheel speed, in proportion below it.
  double motor_disturbance_rad = 0.0;
  double max_wheel_speed_rad_s = 1.0;  // what "full wheel speed" is
  FaultWindow freeze{};                // the sensor sends nothing: its last sample again, stamp ageing
  // A sample older than this is no sample: a timeout, as the NMEA and HID drivers say it.
  double stale_after_s = 0.5;
};

class SimCompass final : public hal::Compass {
 public:
  SimCompass(std::string name, SimWorld& world, const hal::Clock& clock, SimCompassConfig config);
  hal::Result<hal::CompassSample> read() override;

 private:
  hal::Result<hal::ConfigureReport> on_configure() override;
  hal::Result<void> on_start() override { return hal::ok(); }
  hal::Result<void> on_stop() override { return hal::ok(); }

  SimWorld& world_;
  const hal::Clock& clock_;
  SimCompassConfig config_;
  std::uint64_t seed_;  // noise keyed by sample index: independent of how often it is read
  hal::CompassSample last_;
  bool have_sample_ = false;
};

}  // namespace touchline::mocks
