#include "touchline/mocks/sim_world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace touchline::mocks {

SimWorld::SimWorld(const SimWorldConfig& config) : config_(config), history_(kHistory), rng_(config.seed) {
  const auto& r = config.robot;
  if (!(config.field.length_m > 0.0) || !(config.field.width_m > 0.0)) {
    throw std::invalid_argument("sim world: the field must have a positive length and width");
  }
  if (!(r.wheel_radius_m > 0.0) || !(r.wheel_base_m > 0.0)) {
    throw std::invalid_argument("sim world: wheel radius and wheel base must be positive");
  }
  if (config.step <= hal::Duration::zero()) throw std::invalid_argument("sim world: the step must be positive");
  if (std::abs(r.start.x_m) > config.field.length_m / 2 || std::abs(r.start.y_m) > config.field.width_m / 2) {
    throw std::invalid_argument("sim world: the robot starts outside the field");
  }
  for (auto& e : radius_error_) e = r.radius_error_std * unit_normal_(rng_);
  state_.time = config.start;
  state_.pose = config.robot.start;
  history_[0] = state_;
}

std::uint64_t SimWorld::device_seed(std::string_view device_name) const {
  // FNV-1a of the name, mixed with the world's seed (splitmix64 finaliser).
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (char c : device_name) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  std::uint64_t z = h ^ (config_.seed + 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

void SimWorld::set_start(hal::Timestamp t) {
  std::lock_guard lock(mutex_);
  if (step_index_ != 0) throw std::logic_error("sim world: set_start() after the world has stepped");
  config_.start = t;
  state_.time = t;
  history_[0] = state_;
}

void SimWorld::command_wheel_speeds(hal::Timestamp t, double left_rad_s, double right_rad_s) {
  std::lock_guard lock(mutex_);
  advance_locked(t);
  command_ = {left_rad_s, right_rad_s};
}

void SimWorld::advance_to(hal::Timestamp t) {
  std::lock_guard lock(mutex_);
  advance_locked(t);
}

void SimWorld::advance_locked(hal::Timestamp t) {
  const double dt = hal::to_seconds(config_.step);
  while (state_.time + config_.step <= t) {
    step_once(dt);
    state_.time += config_.step;
    ++step_index_;
    history_[static_cast<std::size_t>(step_index_) % kHistory] = state_;
  }
}

SimWorldState SimWorld::state_at(hal::Timestamp t) {
  std::lock_guard lock(mutex_);
  if (t >= state_.time) {
    advance_locked(t);
    return state_;
  }
  // The grid step at or before t, counted from the start.
  const std::int64_t k = (t - config_.start).count() / config_.step.count();
  if (k < 0 || step_index_ - k >= static_cast<std::int64_t>(kHistory)) {
    ++history_misses_;
    const std::int64_t oldest = std::max<std::int64_t>(0, step_index_ - static_cast<std::int64_t>(kHistory) + 1);
    return history_[static_cast<std::size_t>(oldest) % kHistory];
  }
  return history_[static_cast<std::size_t>(k) % kHistory];
}

hal::Timestamp SimWorld::time() const {
  std::lock_guard lock(mutex_);
  return state_.time;
}

SimWorldState SimWorld::current() const {
  std::lock_guard lock(mutex_);
  return state_;
}

std::uint64_t SimWorld::wall_contacts() const {
  std::lock_guard lock(mutex_);
  return wall_contacts_;
}

std::uint64_t SimWorld::history_misses() const {
  std::lock_guard lock(mutex_);
  return history_misses_;
}

void SimWorld::step_once(double dt) {
  const auto& r = config_.robot;
  const double alpha = r.motor_time_constant_s > 0.0 ? 1.0 - std::exp(-dt / r.motor_time_constant_s) : 1.0;
  std::array<double, 2> ground{};
  // Slip: each wheel's ground speed differs from its rim speed by a relative error that
  // wanders as an Ornstein-Uhlenbeck process (stationary std slip_std, correlation time
  // kSlipCorrelation_s), plus the fixed error of that wheel's effective radius.
  const double decay = dt / kSlipCorrelation_s;
  const double kick = r.slip_std * std::sqrt(2.0 * decay);
  auto& speed = state_.wheel_speed_rad_s;
  for (std::size_t i = 0; i < 2; ++i) {
    speed[i] += alpha * (command_[i] - speed[i]);
    state_.wheel_angle_rad[i] += speed[i] * dt;
    slip_[i] += -slip_[i] * decay + kick * unit_normal_(rng_);
    ground[i] = speed[i] * r.wheel_radius_m * (1.0 + radius_error_[i] + slip_[i]);
  }
  // Exact arc of a differential drive over the step.
  const double v = (ground[0] + ground[1]) / 2.0;
  const double w = (ground[1] - ground[0]) / r.wheel_base_m;
  auto& pose = state_.pose;
  const double heading = pose.theta_rad + w * dt / 2.0;
  const double x = pose.x_m + v * dt * std::cos(heading);
  const double y = pose.y_m + v * dt * std::sin(heading);
  pose.theta_rad = hal::wrap_angle(pose.theta_rad + w * dt);

  const double max_x = config_.field.length_m / 2.0 - r.body_radius_m;
  const double max_y = config_.field.width_m / 2.0 - r.body_radius_m;
  const double cx = std::clamp(x, -max_x, max_x);
  const double cy = std::clamp(y, -max_y, max_y);
  const bool touching = cx != x || cy != y;
  if (touching && !touching_wall_) ++wall_contacts_;
  touching_wall_ = touching;
  pose.x_m = cx;
  pose.y_m = cy;
}

double SimWorld::distance_to_wall(double x_m, double y_m, double bearing_rad) const {
  const double hx = config_.field.length_m / 2.0;
  const double hy = config_.field.width_m / 2.0;
  const double dx = std::cos(bearing_rad);
  const double dy = std::sin(bearing_rad);
  double best = std::numeric_limits<double>::infinity();
  if (dx > 1e-12) best = std::min(best, (hx - x_m) / dx);
  if (dx < -1e-12) best = std::min(best, (-hx - x_m) / dx);
  if (dy > 1e-12) best = std::min(best, (hy - y_m) / dy);
  if (dy < -1e-12) best = std::min(best, (-hy - y_m) / dy);
  return std::max(best, 0.0);
}

}  // namespace touchline::mocks
