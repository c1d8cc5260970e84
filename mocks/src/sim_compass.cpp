#include "touchline/mocks/sim_compass.hpp"

#include "touchline/mocks/counter_noise.hpp"

#include <algorithm>
#include <cmath>

namespace touchline::mocks {

SimCompass::SimCompass(std::string name, SimWorld& world, const hal::Clock& clock, SimCompassConfig config)
    : Compass(std::move(name)), world_(world), clock_(clock), config_(config), seed_(world.device_seed(this->name())) {}

hal::Result<hal::ConfigureReport> SimCompass::on_configure() {
  if (!(config_.rate_hz > 0.0)) return error(hal::ErrorCode::invalid_argument, "rate_hz must be positive");
  return hal::ConfigureReport::valid();
}

hal::Result<hal::CompassSample> SimCompass::read() {
  if (auto active = require_active(); !active) return active.error();
  const hal::Timestamp now = clock_.now();
  const auto period = hal::from_seconds(1.0 / config_.rate_hz);
  // The sensor samples on its own grid from the world's start, whenever it is read;
  // between samples a read returns the newest one again, with its own (older) stamp.
  const auto start = world_.config().start;
  const hal::Timestamp newest = start + period * ((now - start) / period);
  if (have_sample_ && config_.freeze.active(now, start)) {
    // Frozen: the same sample with its old stamp, until it is too old to be one.
    const double age_s = hal::to_seconds(now - last_.stamp);
    if (age_s > config_.stale_after_s) {
      return track(hal::Result<hal::CompassSample>(
          hal::Error::format(hal::ErrorCode::timeout, name(), "no heading for %.0f ms", age_s * 1e3)));
    }
    return track(hal::Result<hal::CompassSample>(last_));
  }
  if (!have_sample_ || newest > last_.stamp) {
    const auto state = world_.state_at(newest);
    // The motors' current, as the fastest wheel's share of full speed.
    double fastest = 0.0;
    for (double w : state.wheel_speed_rad_s) fastest = std::max(fastest, std::abs(w));
    const double current = fastest / config_.max_wheel_speed_rad_s;
    const double drift = config_.drift_rad_per_s * hal::to_seconds(newest - start);
    const auto sample_index = static_cast<std::uint64_t>((newest - start) / period);
    last_.heading_rad = hal::wrap_angle(state.pose.theta_rad + config_.bias_rad + drift +
                                        config_.motor_disturbance_rad * std::min(current, 1.0) +
                                        config_.noise_std_rad * counter_normal(seed_, sample_index));
    last_.variance_rad2 = config_.noise_std_rad * config_.noise_std_rad;
    last_.stamp = newest;
    have_sample_ = true;
  }
  return track(hal::Result<hal::CompassSample>(last_));
}

}  // namespace touchline::mocks
