#include "touchline/behaviour/potential_field.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace touchline::behaviour {

namespace {
constexpr double kMinGapM = 0.005;  // the repulsion's pole, kept finite at contact
constexpr double kStepM = 0.005;    // the central differences' step
constexpr double kWallEchoM = 0.08;  // an echo this near a wall is the wall
}  // namespace

PotentialField::PotentialField(const PotentialFieldConfig& config) : config_(config) {
  if (!(config.field_length_m > 0.0) || !(config.field_width_m > 0.0)) {
    throw std::invalid_argument("potential field: the field needs a positive length and width");
  }
  if (!(config.influence_m > kMinGapM) || !(config.attraction > 0.0) || !(config.repulsion >= 0.0)) {
    throw std::invalid_argument("potential field: the influence and attraction must be positive, the repulsion not negative");
  }
}

void PotentialField::add_echo(hal::Timestamp now, const hal::Pose2& pose, double forward_m, double range_m) {
  if (!(range_m < config_.sonar_memory_m) || range_m < 0.0) return;
  const double ahead = forward_m + range_m;
  const std::array<double, 2> at = {pose.x_m + ahead * std::cos(pose.theta_rad), pose.y_m + ahead * std::sin(pose.theta_rad)};
  // An echo off a wall (or through a goal's mouth, off its back) is the map's already.
  if (std::abs(at[0]) > config_.field_length_m / 2.0 - kWallEchoM ||
      std::abs(at[1]) > config_.field_width_m / 2.0 - kWallEchoM) {
    return;
  }
  obstacle_[next_] = at;
  expires_at_[next_] = now + hal::from_seconds(config_.obstacle_memory_s);
  used_[next_] = true;
  next_ = (next_ + 1) % kObstacles;
}

void PotentialField::add_contact(hal::Timestamp now, std::array<double, 2> at) {
  const std::size_t i = kObstacles + next_contact_;
  obstacle_[i] = at;
  expires_at_[i] = now + hal::from_seconds(config_.contact_memory_s);
  used_[i] = true;
  next_contact_ = (next_contact_ + 1) % kContacts;
}

void PotentialField::set_gap(std::array<double, 2> center, double width_m) {
  gap_center_ = center;
  gap_width_m_ = width_m;
}

std::size_t PotentialField::obstacles(hal::Timestamp now) const {
  std::size_t n = 0;
  for (std::size_t i = 0; i < obstacle_.size(); ++i) n += used_[i] && now <= expires_at_[i] ? 1 : 0;
  return n;
}

// k_r / 2 (1/d - 1/d0)^2, weighted by how much the robot faces the obstacle.
double PotentialField::wall_term(double gap_m, double bearing_rad, double theta) const {
  if (gap_m >= config_.influence_m) return 0.0;
  const double d = std::max(gap_m, kMinGapM);
  const double u = 1.0 / d - 1.0 / config_.influence_m;
  return 0.5 * config_.repulsion * u * u * 0.5 * (1.0 + std::cos(bearing_rad - theta));
}

double PotentialField::repulsion(double x, double y, double theta, hal::Timestamp now) const {
  const double hx = config_.field_length_m / 2.0, hy = config_.field_width_m / 2.0, r = config_.body_radius_m;
  // Each wall's nearest point to (x, y), unless it lies in the gap: the wall's line (x
  // or y constant), where along it the point is, the gap from the body, the bearing.
  struct Wall {
    bool along_y;  // the wall x = line, running along y
    double line, along, gap, bearing;
  };
  const double pi = std::numbers::pi;
  const std::array<Wall, 4> walls = {{{true, hx, y, hx - x - r, 0.0},
                                      {true, -hx, y, x + hx - r, pi},
                                      {false, hy, x, hy - y - r, pi / 2.0},
                                      {false, -hy, x, y + hy - r, -pi / 2.0}}};
  double u = 0.0;
  for (const auto& w : walls) {
    const double gap_line = w.along_y ? gap_center_[0] : gap_center_[1];
    const double gap_along = w.along_y ? gap_center_[1] : gap_center_[0];
    const bool in_gap = gap_width_m_ > 0.0 && std::abs(gap_line - w.line) < 1e-6 &&
                        std::abs(w.along - gap_along) < gap_width_m_ / 2.0;
    if (!in_gap) u += wall_term(w.gap, w.bearing, theta);
  }
  for (std::size_t i = 0; i < obstacle_.size(); ++i) {
    if (!used_[i] || now > expires_at_[i]) continue;
    const double dx = obstacle_[i][0] - x, dy = obstacle_[i][1] - y;
    u += wall_term(std::hypot(dx, dy) - r, std::atan2(dy, dx), theta);
  }
  return u;
}

double PotentialField::potential(const hal::Pose2& pose, std::array<double, 2> target, hal::Timestamp now) const {
  return config_.attraction * std::hypot(target[0] - pose.x_m, target[1] - pose.y_m) +
         repulsion(pose.x_m, pose.y_m, pose.theta_rad, now);
}

hal::BodyTwist PotentialField::twist(const hal::Pose2& pose, std::array<double, 2> target, hal::Timestamp now,
                                     double speed, double max_turn) const {
  const double x = pose.x_m, y = pose.y_m, th = pose.theta_rad;
  // The attraction's descent is the unit vector to the target, times k_a.
  const double tx = target[0] - x, ty = target[1] - y;
  const double to_target = std::max(std::hypot(tx, ty), 1e-9);
  double fx = config_.attraction * tx / to_target, fy = config_.attraction * ty / to_target;
  // The repulsion's, by central differences; then its tangential push, to the target's side.
  const double rx = -(repulsion(x + kStepM, y, th, now) - repulsion(x - kStepM, y, th, now)) / (2.0 * kStepM);
  const double ry = -(repulsion(x, y + kStepM, th, now) - repulsion(x, y - kStepM, th, now)) / (2.0 * kStepM);
  const double side = (-ry * tx + rx * ty) >= 0.0 ? 1.0 : -1.0;  // (-ry, rx) points the target's way
  fx += rx - side * config_.vortex * ry;
  fy += ry + side * config_.vortex * rx;
  const double heading_error = hal::wrap_angle(std::atan2(fy, fx) - th);
  const double w = std::clamp(config_.heading_gain_per_s * heading_error, -max_turn, max_turn);
  const double facing = std::max(0.0, std::cos(heading_error));
  const double push = std::min(1.0, std::hypot(fx, fy) / config_.attraction);  // slow where the forces cancel
  return {speed * facing * facing * push, 0.0, w};
}

}  // namespace touchline::behaviour
