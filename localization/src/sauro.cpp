#include "touchline/localization/sauro.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "touchline/localization/geometry.hpp"

namespace touchline::localization {

namespace {
constexpr FixMethod kPair = FixMethod::sauro_two_landmarks;
constexpr FixMethod kThree = FixMethod::sauro_three_landmarks;
constexpr FixMethod kLeast = FixMethod::sauro_least_squares;

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

Eigen::Vector2d direction(double angle) { return {std::cos(angle), std::sin(angle)}; }

bool finite_std(double s) { return std::isfinite(s) && s >= 0.0; }

bool good_inputs(std::span<const LandmarkBearing> seen, const CompassReading& compass) {
  if (!std::isfinite(compass.heading_rad) || !finite_std(compass.std_rad)) return false;
  for (const auto& b : seen)
    if (!b.landmark.allFinite() || !std::isfinite(b.bearing_rad) || !finite_std(b.std_rad)) return false;
  return true;
}

// Are the two sight lines at least min_separation from parallel (in either sense: the
// robot beside both landmarks, or between them)?
bool separated(const LandmarkBearing& a, const LandmarkBearing& b, const SauroConfig& config) {
  return std::abs(std::sin(a.bearing_rad - b.bearing_rad)) >= std::sin(config.min_separation_rad);
}

// Every landmark must lie ahead along its sight line from `pose`.
bool all_ahead(std::span<const LandmarkBearing> seen, const Eigen::Vector3d& pose) {
  for (const auto& b : seen) {
    const Eigen::Vector2d to = b.landmark - pose.head<2>();
    if (!(direction(pose.z() + b.bearing_rad).dot(to) > 1e-9)) return false;
  }
  return true;
}

// The Gauss-Newton normal equations at `pose` for the measurements
//   bearing_i = atan2(Ly_i - y, Lx_i - x) - theta,   compass = theta
// with weights 1/std^2: H = sum J^T W J and g = sum J^T W r, r the wrapped residuals.
// A standard deviation below a microradian counts as one: a zero is a very confident
// measurement, not a division by zero, and the weights stay within what a double inverts.
struct Normal {
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
};

double weight(double std_rad) { return 1.0 / std::max(std_rad * std_rad, 1e-12); }

Normal normal_equations(std::span<const LandmarkBearing> seen, const CompassReading& compass,
                        const Eigen::Vector3d& pose) {
  Normal n;
  for (const auto& b : seen) {
    const double dx = b.landmark.x() - pose.x();
    const double dy = b.landmark.y() - pose.y();
    const double q = dx * dx + dy * dy;
    const Eigen::Vector3d j(dy / q, -dx / q, -1.0);
    const double r = hal::wrap_angle(b.bearing_rad - (std::atan2(dy, dx) - pose.z()));
    const double w = weight(b.std_rad);
    n.h += w * j * j.transpose();
    n.g += w * r * j;
  }
  const double w = weight(compass.std_rad);
  n.h(2, 2) += w;
  n.g(2) += w * hal::wrap_angle(compass.heading_rad - pose.z());
  return n;
}

bool invert(const Eigen::Matrix3d& h, Eigen::Matrix3d& out) {
  bool ok = false;
  h.computeInverseWithCheck(out, ok, 0.0);
  return ok && out.allFinite();
}

PoseFix make_fix(FixMethod method, const Eigen::Vector3d& pose, const Eigen::Matrix3d& cov, hal::Timestamp stamp,
                 std::size_t landmarks) {
  PoseFix f;
  f.method = method;
  f.status = FixStatus::ok;
  f.stamp = stamp;
  f.landmarks = static_cast<std::uint8_t>(std::min<std::size_t>(landmarks, 255));
  f.estimate.pose = {pose.x(), pose.y(), hal::wrap_angle(pose.z())};
  set_covariance(f.estimate, cov);
  return f;
}

// The covariance (J^T W J)^-1 at `pose`; false when singular, or so ill-conditioned that
// the inverse is not a covariance.
bool covariance_at(std::span<const LandmarkBearing> seen, const CompassReading& compass, const Eigen::Vector3d& pose,
                   Eigen::Matrix3d& cov) {
  if (!invert(normal_equations(seen, compass, pose).h, cov)) return false;
  cov = (0.5 * (cov + cov.transpose())).eval();  // eval: the transpose must not read what is being written
  return is_covariance(cov);
}

// Eqs. (1)-(3) in direction form: P = L_a - t_a u_a = L_b - t_b u_b.
FixStatus intersect(const LandmarkBearing& a, const LandmarkBearing& b, double heading, const SauroConfig& config,
                    Eigen::Vector2d& out) {
  if (!separated(a, b, config)) return FixStatus::parallel_bearings;
  const Eigen::Vector2d ua = direction(heading + a.bearing_rad);
  const Eigen::Vector2d ub = direction(heading + b.bearing_rad);
  const Eigen::Vector2d d = a.landmark - b.landmark;
  const double det = cross(ua, ub);
  const double ta = cross(d, ub) / det;
  const double tb = cross(d, ua) / det;
  if (!(ta > 1e-9 && tb > 1e-9)) return FixStatus::landmark_behind;
  out = a.landmark - ta * ua;
  return out.allFinite() ? FixStatus::ok : FixStatus::parallel_bearings;
}
}  // namespace

double bearing_from_image(double u_px, double focal_px, double pan_rad) {
  return hal::wrap_angle(pan_rad - std::atan(u_px / focal_px));
}

PoseFix sauro_two_landmarks(const LandmarkBearing& a, const LandmarkBearing& b, const CompassReading& compass,
                            hal::Timestamp stamp, const SauroConfig& config) {
  const std::array<LandmarkBearing, 2> seen{a, b};
  if (!good_inputs(seen, compass)) return invalid_fix(kPair, FixStatus::bad_measurement, stamp, 2);
  Eigen::Vector2d p;
  if (auto s = intersect(a, b, compass.heading_rad, config, p); s != FixStatus::ok) return invalid_fix(kPair, s, stamp, 2);
  const Eigen::Vector3d pose(p.x(), p.y(), compass.heading_rad);
  Eigen::Matrix3d cov;
  if (!covariance_at(seen, compass, pose, cov)) return invalid_fix(kPair, FixStatus::ill_conditioned, stamp, 2);
  return make_fix(kPair, pose, cov, stamp, 2);
}

SauroTriangle sauro_three_landmarks(std::span<const LandmarkBearing, 3> seen, const CompassReading& compass,
                                    hal::Timestamp stamp, const SauroConfig& config) {
  SauroTriangle t;
  if (!good_inputs(seen, compass)) {
    t.fix = invalid_fix(kThree, FixStatus::bad_measurement, stamp, 3);
    return t;
  }
  constexpr std::array<std::array<int, 2>, 3> kPairs{{{0, 1}, {1, 2}, {0, 2}}};
  for (std::size_t i = 0; i < 3; ++i) {
    const auto s = intersect(seen[static_cast<std::size_t>(kPairs[i][0])], seen[static_cast<std::size_t>(kPairs[i][1])],
                             compass.heading_rad, config, t.pair_fixes[i]);
    if (s != FixStatus::ok) {
      t.fix = invalid_fix(kThree, s, stamp, 3);
      return t;
    }
  }
  t.box_min = t.pair_fixes[0].cwiseMin(t.pair_fixes[1]).cwiseMin(t.pair_fixes[2]);
  t.box_max = t.pair_fixes[0].cwiseMax(t.pair_fixes[1]).cwiseMax(t.pair_fixes[2]);
  const Eigen::Vector2d centre = 0.5 * (t.box_min + t.box_max);
  // Through the corner (hx, hy): hx^2/a^2 + hy^2/b^2 = 1; least area at a = sqrt(2) hx.
  const Eigen::Vector2d half = 0.5 * (t.box_max - t.box_min);
  t.semi_axis_x_m = std::sqrt(2.0) * half.x();
  t.semi_axis_y_m = std::sqrt(2.0) * half.y();
  const double sx = std::max(t.semi_axis_x_m, config.min_ellipse_std_m);
  const double sy = std::max(t.semi_axis_y_m, config.min_ellipse_std_m);
  const Eigen::Matrix3d cov = Eigen::Vector3d(sx * sx, sy * sy, compass.std_rad * compass.std_rad).asDiagonal();
  t.fix = make_fix(kThree, Eigen::Vector3d(centre.x(), centre.y(), compass.heading_rad), cov, stamp, 3);
  return t;
}

PoseFix sauro_least_squares(std::span<const LandmarkBearing> seen, const CompassReading& compass, hal::Timestamp stamp,
                            const SauroConfig& config) {
  const std::size_t n = seen.size();
  if (n < 2) return invalid_fix(kLeast, FixStatus::too_few_landmarks, stamp, n);
  if (!good_inputs(seen, compass)) return invalid_fix(kLeast, FixStatus::bad_measurement, stamp, n);
  bool any_separated = false;
  for (std::size_t i = 0; i < n && !any_separated; ++i)
    for (std::size_t j = i + 1; j < n && !any_separated; ++j) any_separated = separated(seen[i], seen[j], config);
  if (!any_separated) return invalid_fix(kLeast, FixStatus::parallel_bearings, stamp, n);

  // Start: the point nearest every sight line at the compass heading, n_i . (P - L_i) = 0
  // with n_i the lines' normals, weighted by 1/(std r)^2 once the ranges r are known
  // (a bearing's error moves its line by about r times its angle).
  const double heading = compass.heading_rad;
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  for (int pass = 0; pass < 2; ++pass) {
    Eigen::Matrix2d a = Eigen::Matrix2d::Zero();
    Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
    for (const auto& b : seen) {
      const double phi = heading + b.bearing_rad;
      const Eigen::Vector2d normal(-std::sin(phi), std::cos(phi));
      const double range2 = pass == 0 ? 1.0 : std::max((b.landmark - p).squaredNorm(), 1e-6);
      const double w = weight(b.std_rad) / range2;
      a += w * normal * normal.transpose();
      rhs += w * normal * normal.dot(b.landmark);
    }
    Eigen::Matrix2d inverse;
    bool ok = false;
    a.computeInverseWithCheck(inverse, ok, 0.0);
    if (!ok || !inverse.allFinite()) return invalid_fix(kLeast, FixStatus::parallel_bearings, stamp, n);
    p = inverse * rhs;
  }
  // A sight line that has its landmark behind the start would pull Gauss-Newton through
  // a residual of half a turn: the measurements contradict each other.
  Eigen::Vector3d pose(p.x(), p.y(), heading);
  if (!all_ahead(seen, pose)) return invalid_fix(kLeast, FixStatus::landmark_behind, stamp, n);
  bool converged = false;
  for (int it = 0; it < config.max_iterations && !converged; ++it) {
    const Normal ne = normal_equations(seen, compass, pose);
    Eigen::Matrix3d inverse;
    if (!invert(ne.h, inverse)) return invalid_fix(kLeast, FixStatus::ill_conditioned, stamp, n);
    const Eigen::Vector3d step = inverse * ne.g;
    if (!step.allFinite()) return invalid_fix(kLeast, FixStatus::not_converged, stamp, n);
    pose += step;
    pose.z() = hal::wrap_angle(pose.z());
    converged = step.cwiseAbs().maxCoeff() < config.step_tolerance;
  }
  if (!converged) return invalid_fix(kLeast, FixStatus::not_converged, stamp, n);
  if (!all_ahead(seen, pose)) return invalid_fix(kLeast, FixStatus::landmark_behind, stamp, n);
  Eigen::Matrix3d cov;
  if (!covariance_at(seen, compass, pose, cov)) return invalid_fix(kLeast, FixStatus::ill_conditioned, stamp, n);
  return make_fix(kLeast, pose, cov, stamp, n);
}

}  // namespace touchline::localization
