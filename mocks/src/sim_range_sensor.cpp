#include "touchline/mocks/sim_range_sensor.hpp"

#include <algorithm>

namespace touchline::mocks {

SimRangeSensor::SimRangeSensor(std::string name, SimWorld& world, const hal::Clock& clock, SimRangeSensorConfig config)
    : RangeSensor(std::move(name)), world_(world), clock_(clock), config_(config), rng_(world.device_seed(this->name())) {}

hal::Result<hal::ConfigureReport> SimRangeSensor::on_configure() {
  if (!(config_.limits.min_m >= 0.0) || !(config_.limits.max_m > config_.limits.min_m)) {
    return error(hal::ErrorCode::invalid_argument, "range limits need 0 <= min_m < max_m");
  }
  return hal::ConfigureReport::valid();
}

hal::Result<hal::RangeSample> SimRangeSensor::read() {
  if (auto active = require_active(); !active) return active.error();
  const hal::Timestamp now = clock_.now();
  const auto pose = world_.state_at(now).pose;
  const double truth = world_.distance_to_wall(pose.x_m, pose.y_m, pose.theta_rad + config_.mount_angle_rad);
  const double measured = std::max(truth + config_.noise_std_m * noise_(rng_), config_.limits.min_m);
  hal::RangeSample sample;
  sample.valid = measured <= config_.limits.max_m;
  sample.distance_m = sample.valid ? measured : config_.limits.max_m;
  sample.stamp = now;
  return track(hal::Result<hal::RangeSample>(sample));
}

}  // namespace touchline::mocks
