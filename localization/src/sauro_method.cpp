#include "touchline/localization/sauro_method.hpp"

#include <cmath>
#include <stdexcept>

#include "touchline/hal/geometry.hpp"

namespace touchline::localization {

namespace {
FixMethod method_of(SauroSolver solver, std::size_t landmarks) {
  if (solver == SauroSolver::least_squares) return FixMethod::sauro_least_squares;
  return landmarks >= 3 ? FixMethod::sauro_three_landmarks : FixMethod::sauro_two_landmarks;
}

bool positive(double x) { return std::isfinite(x) && x > 0.0; }
}  // namespace

SauroMethod::SauroMethod(const SauroMethodConfig& config) : config_(config) {
  if (config.beacons.size() < 2 || config.beacons.size() > SauroMethodConfig::kMaxBeacons) {
    throw std::invalid_argument("sauro: " + std::to_string(config.beacons.size()) +
                                " beacons; the method needs 2 to " + std::to_string(SauroMethodConfig::kMaxBeacons));
  }
  if (!positive(config.bearing_std_rad) || !positive(config.compass_std_rad) || !positive(config.gate_sigmas) ||
      !std::isfinite(config.camera_forward_m)) {
    throw std::invalid_argument("sauro: the bearing and compass standard deviations and the gate must be positive");
  }
  for (const auto& b : config.beacons) {
    if (!b.allFinite()) throw std::invalid_argument("sauro: a beacon's position is not finite");
    beacons_[beacon_count_++] = b;
  }
  config_.beacons = {};  // the caller's storage is not kept
}

PoseFix SauroMethod::locate(const MethodInputs& in) {
  if (in.percepts == nullptr) return invalid_fix(FixMethod::sauro_three_landmarks, FixStatus::no_measurement, in.now);
  const vision::Percepts& p = *in.percepts;
  const hal::Timestamp stamp = p.capture_time;
  if (p.outcome != vision::FrameOutcome::processed || p.beacon_count == 0 || in.compass == nullptr ||
      in.estimate == nullptr) {
    return invalid_fix(FixMethod::sauro_three_landmarks, FixStatus::no_measurement, stamp);
  }
  ++counters_.frames;
  const double heading = in.compass->heading_rad;
  const double compass_var = config_.compass_std_rad * config_.compass_std_rad;
  const double bearing_var = config_.bearing_std_rad * config_.bearing_std_rad;

  // Each beacon's direction from where the estimate puts the camera, and how uncertain
  // that prediction is: the position covariance across the line of sight over the range,
  // plus the compass (the spots' directions are turned into the field by it) and the
  // bearing itself.
  const PoseEstimate& e = *in.estimate;
  const Eigen::Vector2d camera(e.pose.x_m + config_.camera_forward_m * std::cos(e.pose.theta_rad),
                               e.pose.y_m + config_.camera_forward_m * std::sin(e.pose.theta_rad));
  Eigen::Matrix2d position_cov;
  position_cov << e.cov(0, 0), e.cov(0, 1), e.cov(1, 0), e.cov(1, 1);
  std::array<double, SauroMethodConfig::kMaxBeacons> predicted{}, gate{};
  for (std::size_t j = 0; j < beacon_count_; ++j) {
    const Eigen::Vector2d d = beacons_[j] - camera;
    const double q = std::max(d.squaredNorm(), 1e-6);
    const Eigen::Vector2d jac(d.y() / q, -d.x() / q);  // of the direction, by the camera's position
    const double var = std::max(0.0, jac.dot(position_cov * jac)) + compass_var + bearing_var;
    predicted[j] = std::atan2(d.y(), d.x());
    gate[j] = config_.gate_sigmas * std::sqrt(var);
  }

  // Each spot to the one beacon within its gate; none or several: the spot is not used.
  constexpr std::size_t kSpots = vision::Percepts::kMaxBeacons;
  std::array<int, kSpots> match{};
  match.fill(-1);
  const std::size_t spots = std::min<std::size_t>(p.beacon_count, kSpots);
  for (std::size_t i = 0; i < spots; ++i) {
    const double seen = heading + p.beacons[i].bearing_rad;
    int candidate = -1, candidates = 0;
    for (std::size_t j = 0; j < beacon_count_; ++j) {
      if (std::abs(hal::wrap_angle(seen - predicted[j])) > gate[j]) continue;
      candidate = static_cast<int>(j);
      ++candidates;
    }
    if (candidates == 0) {
      ++counters_.spots_unmatched;
    } else if (candidates > 1) {
      ++counters_.spots_ambiguous;
    } else {
      match[i] = candidate;
    }
  }
  // A beacon claimed by two spots: neither can be trusted to be it.
  std::array<int, SauroMethodConfig::kMaxBeacons> claims{};
  for (std::size_t i = 0; i < spots; ++i)
    if (match[i] >= 0) ++claims[static_cast<std::size_t>(match[i])];
  for (std::size_t i = 0; i < spots; ++i) {
    if (match[i] < 0) continue;
    if (claims[static_cast<std::size_t>(match[i])] > 1) {
      match[i] = -1;
      ++counters_.spots_ambiguous;
    } else {
      ++counters_.spots_matched;
    }
  }

  // The matched bearings in the beacons' order (so that the ellipse's pair fixes are
  // always the same pairs).
  std::array<LandmarkBearing, SauroMethodConfig::kMaxBeacons> seen{};
  std::size_t n = 0;
  for (std::size_t j = 0; j < beacon_count_; ++j) {
    for (std::size_t i = 0; i < spots; ++i) {
      if (match[i] != static_cast<int>(j)) continue;
      seen[n++] = {beacons_[j], p.beacons[i].bearing_rad, config_.bearing_std_rad};
    }
  }
  if (n < 2) return invalid_fix(method_of(config_.solver, n), FixStatus::too_few_landmarks, stamp, n);

  const CompassReading compass{heading, config_.compass_std_rad};
  PoseFix fix;
  if (config_.solver == SauroSolver::least_squares) {
    fix = sauro_least_squares(std::span<const LandmarkBearing>(seen.data(), n), compass, stamp, config_.geometry);
  } else if (n >= 3) {
    // The paper's method uses three: with more beacons matched, the first three of the field's order.
    triangle_ = sauro_three_landmarks(std::span<const LandmarkBearing, 3>(seen.data(), 3), compass, stamp,
                                      config_.geometry);
    fix = triangle_.fix;
  } else {
    fix = sauro_two_landmarks(seen[0], seen[1], compass, stamp, config_.geometry);
  }
  if (!fix.valid()) return fix;
  // From the camera's centre of projection back to the robot's centre.
  const double h = fix.estimate.pose.theta_rad;
  fix.estimate.pose.x_m -= config_.camera_forward_m * std::cos(h);
  fix.estimate.pose.y_m -= config_.camera_forward_m * std::sin(h);
  return fix;
}

}  // namespace touchline::localization
