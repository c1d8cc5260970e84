#include "touchline/mocks/percept_oracle.hpp"

#include <array>
#include <cmath>

namespace touchline::mocks {

namespace {
constexpr std::array<field::LandmarkKind, 5> kKinds = {field::LandmarkKind::pole, field::LandmarkKind::beacon,
                                                      field::LandmarkKind::coded, field::LandmarkKind::corner,
                                                      field::LandmarkKind::goal};
constexpr double kCodedVisibleRad = 75.0 * 3.14159265358979323846 / 180.0;
}  // namespace

PerceptOracle::PerceptOracle(SimWorld& world, field::Field field, PerceptOracleConfig config, std::uint64_t seed)
    : world_(world), field_(std::move(field)), config_(config), rng_(seed) {}

std::size_t PerceptOracle::count(field::LandmarkKind kind) const {
  switch (kind) {
    case field::LandmarkKind::pole: return field_.poles.size();
    case field::LandmarkKind::beacon: return field_.beacons.size();
    case field::LandmarkKind::coded: return field_.coded_landmarks.size();
    case field::LandmarkKind::corner: return field_.corners.size();
    case field::LandmarkKind::goal: return field_.goals.size();
  }
  return 0;
}

std::array<double, 2> PerceptOracle::position(field::LandmarkKind kind, std::size_t i) const {
  switch (kind) {
    case field::LandmarkKind::pole: return field_.poles[i].position;
    case field::LandmarkKind::beacon: return {field_.beacons[i].position[0], field_.beacons[i].position[1]};
    case field::LandmarkKind::coded: return {field_.coded_landmarks[i].center[0], field_.coded_landmarks[i].center[1]};
    case field::LandmarkKind::corner: return field_.corners[i].position;
    case field::LandmarkKind::goal: return field_.goals[i].center;
  }
  return {};
}

// Does an inner wall cross the line of sight (a landmark on a wall's face is not hidden by
// the wall it hangs on: the crossing must be strictly between the two ends)?
bool PerceptOracle::hidden_by_wall(double x0, double y0, double x1, double y1) const {
  for (const auto& w : field_.walls) {
    const double dx = x1 - x0, dy = y1 - y0;
    const double ex = w.to[0] - w.from[0], ey = w.to[1] - w.from[1];
    const double denom = dx * ey - dy * ex;
    if (std::abs(denom) < 1e-12) continue;
    const double fx = w.from[0] - x0, fy = w.from[1] - y0;
    const double t = (fx * ey - fy * ex) / denom;  // along the sight line
    const double u = (fx * dy - fy * dx) / denom;  // along the wall
    if (t > 1e-6 && t < 1.0 - 0.02 && u >= 0.0 && u <= 1.0) return true;
  }
  return false;
}

std::size_t PerceptOracle::observe(hal::Timestamp t, std::span<field::LandmarkObservation> out) {
  const auto state = world_.state_at(t);
  const auto& pose = state.pose;
  const double look = config_.use_head ? state.head_pan_rad : 0.0;
  std::size_t n = 0;
  for (auto kind : kKinds) {
    for (std::size_t i = 0; i < count(kind) && n < out.size(); ++i) {
      const auto p = position(kind, i);
      const double dx = p[0] - pose.x_m, dy = p[1] - pose.y_m;
      const double range = std::sqrt(dx * dx + dy * dy);
      const double bearing = hal::wrap_angle(std::atan2(dy, dx) - pose.theta_rad);
      if (range > config_.max_range_m || std::abs(hal::wrap_angle(bearing - look)) > config_.fov_rad / 2.0) continue;
      if (hidden_by_wall(pose.x_m, pose.y_m, p[0], p[1])) continue;
      if (kind == field::LandmarkKind::coded) {  // only from its printed side
        const double from = std::atan2(-dy, -dx);  // direction from the code to the robot
        if (std::abs(hal::wrap_angle(from - field_.coded_landmarks[i].facing_rad)) > kCodedVisibleRad) continue;
      }
      if (uniform_(rng_) >= config_.recognition_rate) continue;
      field::LandmarkObservation o;
      o.kind = kind;
      o.index = static_cast<std::uint16_t>(i);
      o.range_std_m = config_.range_noise_rel * range;
      o.bearing_std_rad = config_.bearing_noise_rad;
      o.range_m = std::max(0.0, range + o.range_std_m * normal_(rng_));
      o.bearing_rad = hal::wrap_angle(bearing + o.bearing_std_rad * normal_(rng_));
      o.stamp = t;
      out[n++] = o;
    }
  }
  if (n < out.size() && uniform_(rng_) < config_.false_positive_rate) {
    std::size_t total = 0;
    for (auto kind : kKinds) total += count(kind);
    if (total > 0) {
      auto pick = static_cast<std::size_t>(uniform_(rng_) * static_cast<double>(total));
      for (auto kind : kKinds) {
        if (pick < count(kind)) {
          field::LandmarkObservation o;
          o.kind = kind;
          o.index = static_cast<std::uint16_t>(pick);
          o.range_m = 0.3 + uniform_(rng_) * (config_.max_range_m - 0.3);
          o.bearing_rad = hal::wrap_angle(look + (uniform_(rng_) - 0.5) * config_.fov_rad);
          o.range_std_m = config_.range_noise_rel * o.range_m;
          o.bearing_std_rad = config_.bearing_noise_rad;
          o.stamp = t;
          out[n++] = o;
          break;
        }
        pick -= count(kind);
      }
    }
  }
  return n;
}

}  // namespace touchline::mocks
