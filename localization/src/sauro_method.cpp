#include "touchline/localization/sauro_method.hpp"

#include <cmath>
#include <stdexcept>

#include "touchline/hal/geometry.hpp"
#include "touchline/localization/geometry.hpp"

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
  const double heading = hal::wrap_angle(in.compass->heading_rad - config_.compass_offset_rad);
  const double compass_var = config_.compass_std_rad * config_.compass_std_rad;
  const double bearing_var = config_.bearing_std_rad * config_.bearing_std_rad;

  // Each beacon's direction from where the estimate puts the camera, and how uncertain it
  // is apart from the heading: the position covariance across the line of sight over the
  // range, and the spot's bearing.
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
    predicted[j] = std::atan2(d.y(), d.x());
    gate[j] = config_.gate_sigmas * std::sqrt(std::max(0.0, jac.dot(position_cov * jac)) + bearing_var);
  }
  // The heading error (the compass's) turns every spot's direction alike, by up to this.
  const double heading_gate = config_.gate_sigmas * std::sqrt(compass_var);

  // Hypotheses: spot a is beacon b, so the heading is off by shift = seen_a - predicted_b
  // (within the heading's gate). Under a shift every spot goes to the one beacon within its
  // own, narrower gate, or to none. The hypothesis that places the most spots wins; a
  // different placement with as many is a tie, and a tie is ambiguous: no spot is used.
  constexpr std::size_t kSpots = vision::Percepts::kMaxBeacons;
  const std::size_t spots = std::min<std::size_t>(p.beacon_count, kSpots);
  std::array<double, kSpots> seen_dir{};
  for (std::size_t i = 0; i < spots; ++i) seen_dir[i] = heading + p.beacons[i].bearing_rad;
  std::array<int, kSpots> match{}, trial{};
  match.fill(-1);
  std::size_t best = 0;
  bool tie = false;
  for (std::size_t a = 0; a < spots; ++a) {
    for (std::size_t b = 0; b < beacon_count_; ++b) {
      const double shift = hal::wrap_angle(seen_dir[a] - predicted[b]);
      if (std::abs(shift) > heading_gate + gate[b]) continue;
      std::size_t placed = 0;
      std::array<int, SauroMethodConfig::kMaxBeacons> claims{};
      for (std::size_t i = 0; i < spots; ++i) {
        trial[i] = -1;
        int candidates = 0;
        for (std::size_t j = 0; j < beacon_count_; ++j) {
          if (std::abs(hal::wrap_angle(seen_dir[i] - shift - predicted[j])) > gate[j]) continue;
          trial[i] = static_cast<int>(j);
          ++candidates;
        }
        if (candidates > 1) trial[i] = -1;  // two beacons within one spot's gate
        if (trial[i] >= 0) ++claims[static_cast<std::size_t>(trial[i])];
      }
      for (std::size_t i = 0; i < spots; ++i) {
        if (trial[i] >= 0 && claims[static_cast<std::size_t>(trial[i])] > 1) trial[i] = -1;  // one beacon, two spots
        placed += trial[i] >= 0 ? 1 : 0;
      }
      if (placed > best) {
        best = placed;
        match = trial;
        tie = false;
      } else if (placed == best && placed > 0 && trial != match) {
        tie = true;
      }
    }
  }
  if (tie) {
    counters_.spots_ambiguous += spots;
    match.fill(-1);
  } else {
    counters_.spots_matched += best;
    counters_.spots_unmatched += spots - best;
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
    const std::span<const LandmarkBearing, 3> three(seen.data(), 3);
    triangle_ = sauro_three_landmarks(three, compass, stamp, config_.geometry);
    fix = triangle_.fix;
    // What the ellipse leaves out: the heading error turns the three pair fixes together,
    // so it moves the centre without widening the ellipse. Its share, by how far the
    // centre moves for a small turn of the heading (and of the camera's offset with it).
    if (fix.valid()) {
      constexpr double kTurn = 1e-5;
      const SauroTriangle turned =
          sauro_three_landmarks(three, {heading + kTurn, config_.compass_std_rad}, stamp, config_.geometry);
      if (turned.fix.valid()) {
        const double h = fix.estimate.pose.theta_rad;
        const Eigen::Vector3d v((turned.fix.estimate.pose.x_m - fix.estimate.pose.x_m) / kTurn +
                                    config_.camera_forward_m * std::sin(h),
                                (turned.fix.estimate.pose.y_m - fix.estimate.pose.y_m) / kTurn -
                                    config_.camera_forward_m * std::cos(h),
                                1.0);
        Eigen::Matrix3d cov = covariance_matrix(fix.estimate);
        cov(2, 2) = 0.0;  // the heading's variance comes in with v below
        cov += compass_var * v * v.transpose();
        fusion_ = fix;
        set_covariance(fusion_.estimate, cov);
        has_fusion_ = true;
      }
    }
  } else {
    fix = sauro_two_landmarks(seen[0], seen[1], compass, stamp, config_.geometry);
  }
  if (!fix.valid()) return fix;
  // From the camera's centre of projection back to the robot's centre.
  const double h = fix.estimate.pose.theta_rad;
  fix.estimate.pose.x_m -= config_.camera_forward_m * std::cos(h);
  fix.estimate.pose.y_m -= config_.camera_forward_m * std::sin(h);
  if (has_fusion_ && fusion_.stamp == fix.stamp) fusion_.estimate.pose = fix.estimate.pose;
  return fix;
}

PoseFix SauroMethod::fusable(const PoseFix& fix) const {
  if (!has_fusion_ || fix.method != FixMethod::sauro_three_landmarks || fusion_.stamp != fix.stamp ||
      fusion_.estimate.pose.x_m != fix.estimate.pose.x_m || fusion_.estimate.pose.y_m != fix.estimate.pose.y_m) {
    return fix;
  }
  return fusion_;
}

}  // namespace touchline::localization
