#include "touchline/localization/ballblaster_ekf.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "touchline/hal/geometry.hpp"
#include "touchline/localization/midstep_motion.hpp"
#include "touchline/vision/view_geometry.hpp"

namespace touchline::localization {

namespace {

bool positive_definite(const Eigen::Matrix2d& m) {
  if (!m.allFinite() || std::abs(m(0, 1) - m(1, 0)) > 1e-9 * (std::abs(m(0, 0)) + std::abs(m(1, 1)))) return false;
  return m(0, 0) > 0.0 && m.determinant() > 0.0;
}

bool positive_definite(const Eigen::Matrix3d& m) {
  if (!m.allFinite() || !m.isApprox(m.transpose(), 1e-9)) return false;
  const Eigen::LLT<Eigen::Matrix3d> llt(m);
  return llt.info() == Eigen::Success;
}

std::optional<std::size_t> find_goal(const field::Field& f, std::string_view name) {
  std::optional<std::size_t> found;
  const auto colour = field::named_color(name);
  for (int pass = 0; pass < 2 && !found; ++pass) {
    for (std::size_t i = 0; i < f.goals.size(); ++i) {
      const bool hit = pass == 0 ? f.goals[i].name == name : (colour && f.goals[i].color == *colour);
      if (!hit) continue;
      if (found) {
        throw std::invalid_argument("ballblaster: field '" + f.name + "' has two " + std::string(name) + " goals");
      }
      found = i;
    }
  }
  return found;
}

}  // namespace

std::string_view to_string(GoalColour colour) { return colour == GoalColour::yellow ? "yellow" : "blue"; }
std::string_view to_string(GoalSide side) { return side == GoalSide::left ? "left" : "right"; }

std::array<std::size_t, 2> goal_indices(const field::Field& f) {
  std::array<std::size_t, 2> out{};
  for (const GoalColour colour : {GoalColour::yellow, GoalColour::blue}) {
    const auto index = find_goal(f, to_string(colour));
    if (!index) {
      throw std::invalid_argument("ballblaster: field '" + f.name + "' has no " + std::string(to_string(colour)) +
                                  " goal (by name or colour); the report's corners need a yellow and a blue one");
    }
    out[colour == GoalColour::yellow ? 0 : 1] = *index;
  }
  return out;
}

GoalCornerSet goal_corners(const field::Field& f) {
  GoalCornerSet set;
  std::size_t n = 0;
  const auto indices = goal_indices(f);
  for (const GoalColour colour : {GoalColour::yellow, GoalColour::blue}) {
    const field::Goal& g = f.goals[indices[colour == GoalColour::yellow ? 0 : 1]];
    if (!(g.width_m > 0.0) || !std::isfinite(g.width_m) || !std::isfinite(g.center[0]) || !std::isfinite(g.center[1]) ||
        !std::isfinite(g.facing_rad)) {
      throw std::invalid_argument("ballblaster: field '" + f.name + "', goal '" + g.name +
                                  "': expected a finite centre and facing and a positive width, found width " +
                                  std::to_string(g.width_m));
    }
    // Facing the goal from the field (the direction facing + pi), left is the facing's
    // clockwise normal: (sin, -cos) of the facing.
    const Eigen::Vector2d centre(g.center[0], g.center[1]);
    const Eigen::Vector2d to_left(std::sin(g.facing_rad), -std::cos(g.facing_rad));
    set[n++] = {colour, GoalSide::left, centre + 0.5 * g.width_m * to_left};
    set[n++] = {colour, GoalSide::right, centre - 0.5 * g.width_m * to_left};
  }
  return set;
}

CornerAngles corner_angles(const hal::CameraIntrinsics& k, const hal::Pixel& pixel, double pan_rad, double tilt_rad) {
  const vision::HeadRay ray = vision::head_ray(k, pixel, tilt_rad);
  return {hal::wrap_angle(vision::ray_bearing(ray, pan_rad)), -vision::ray_elevation(ray)};
}

Eigen::Matrix2d corner_angles_jacobian(const hal::CameraIntrinsics& k, const hal::Pixel& pixel, double pan_rad,
                                       double tilt_rad) {
  constexpr double kStep = 0.05;  // pixels: small against the lens's curvature, large against rounding
  Eigen::Matrix2d j;
  for (int c = 0; c < 2; ++c) {
    hal::Pixel lo = pixel, hi = pixel;
    lo[static_cast<std::size_t>(c)] -= kStep;
    hi[static_cast<std::size_t>(c)] += kStep;
    const CornerAngles a = corner_angles(k, lo, pan_rad, tilt_rad);
    const CornerAngles b = corner_angles(k, hi, pan_rad, tilt_rad);
    j(0, c) = hal::wrap_angle(b.alpha_rad - a.alpha_rad) / (2.0 * kStep);
    j(1, c) = (b.beta_rad - a.beta_rad) / (2.0 * kStep);
  }
  return j;
}

// 5.2.1, f_f.
Eigen::Vector2d triangulate(double alpha_rad, double beta_rad, double height_m) {
  const double d = height_m / std::tan(beta_rad);
  return {d * std::cos(alpha_rad), d * std::sin(alpha_rad)};
}

// 5.2.1, grad f_f, column by column (alpha, beta, h); d/dbeta (1/tan) = -(1 + tan^2)/tan^2.
Eigen::Matrix<double, 2, 3> triangulation_jacobian(double alpha_rad, double beta_rad, double height_m) {
  const double ca = std::cos(alpha_rad), sa = std::sin(alpha_rad), t = std::tan(beta_rad);
  const double dbeta = -height_m * (1.0 + t * t) / (t * t);
  Eigen::Matrix<double, 2, 3> j;
  j << -height_m * sa / t, dbeta * ca, ca / t,  //
      height_m * ca / t, dbeta * sa, sa / t;
  return j;
}

std::optional<CornerObservation> observe_corner(const CornerAngles& angles, double height_m, double forward_m,
                                                const Eigen::Matrix3d& sigma_abh, hal::Timestamp stamp) {
  if (!std::isfinite(angles.alpha_rad) || !std::isfinite(angles.beta_rad) || !std::isfinite(height_m) ||
      !std::isfinite(forward_m) || !sigma_abh.allFinite()) {
    return std::nullopt;
  }
  if (!(height_m > 0.0) || !(angles.beta_rad >= kMinDepressionRad) || !(angles.beta_rad < 1.5707963267948966)) {
    return std::nullopt;
  }
  CornerObservation o;
  o.stamp = stamp;
  o.position = triangulate(angles.alpha_rad, angles.beta_rad, height_m);
  o.position(0) += forward_m;  // from the camera's foot to the robot's centre: a constant
  const Eigen::Matrix<double, 2, 3> j = triangulation_jacobian(angles.alpha_rad, angles.beta_rad, height_m);
  o.covariance = j * sigma_abh * j.transpose();  // Sigma_f = grad f_f Sigma_abh grad f_f^T
  o.covariance = (0.5 * (o.covariance + o.covariance.transpose())).eval();  // eval: no aliasing
  return o;
}

std::optional<CornerObservation> observe_corner(const BallBlasterCamera& camera, const hal::Pixel& pixel,
                                                double pan_rad, double tilt_rad, double pixel_std_px,
                                                double height_std_m, hal::Timestamp stamp) {
  if (!std::isfinite(pixel[0]) || !std::isfinite(pixel[1]) || !std::isfinite(pan_rad) || !std::isfinite(tilt_rad) ||
      !(pixel_std_px >= 0.0) || !std::isfinite(pixel_std_px) || !(height_std_m >= 0.0) ||
      !std::isfinite(height_std_m)) {
    return std::nullopt;
  }
  const CornerAngles angles = corner_angles(camera.intrinsics, pixel, pan_rad, tilt_rad);
  const Eigen::Matrix2d jp = corner_angles_jacobian(camera.intrinsics, pixel, pan_rad, tilt_rad);
  Eigen::Matrix3d sigma = Eigen::Matrix3d::Zero();
  sigma.topLeftCorner<2, 2>() = pixel_std_px * pixel_std_px * jp * jp.transpose();
  sigma(2, 2) = height_std_m * height_std_m;
  return observe_corner(angles, camera.height_m, camera.forward_m, sigma, stamp);
}

std::optional<RangeBearingMeasurement> to_range_bearing(const CornerObservation& o, const Eigen::Vector2d& landmark) {
  const double r = o.position.norm();
  if (!(r > 1e-6) || !o.covariance.allFinite() || !landmark.allFinite()) return std::nullopt;
  // G = d(range, bearing) / d(x, y) of range = |p|, bearing = atan2(y, x).
  Eigen::Matrix2d g;
  g << o.position(0) / r, o.position(1) / r,  //
      -o.position(1) / (r * r), o.position(0) / (r * r);
  const Eigen::Matrix2d c = g * o.covariance * g.transpose();
  RangeBearingMeasurement m;
  m.stamp = o.stamp;
  m.landmark_x_m = landmark(0);
  m.landmark_y_m = landmark(1);
  m.range_m = r;
  m.bearing_rad = std::atan2(o.position(1), o.position(0));
  m.covariance = {c(0, 0), 0.5 * (c(0, 1) + c(1, 0)), 0.5 * (c(0, 1) + c(1, 0)), c(1, 1)};
  return m;
}

std::optional<RangeBearingMeasurement> corner_range_bearing(const BallBlasterCamera& camera, const hal::Pixel& pixel,
                                                            double pan_rad, double tilt_rad, double pixel_std_px,
                                                            double height_std_m, const Eigen::Vector2d& landmark,
                                                            hal::Timestamp stamp) {
  const auto o = observe_corner(camera, pixel, pan_rad, tilt_rad, pixel_std_px, height_std_m, stamp);
  if (!o) return std::nullopt;
  return to_range_bearing(*o, landmark);
}

BallBlasterEkf::BallBlasterEkf(const BallBlasterEkfConfig& config, const GoalCornerSet& corners)
    : config_(config), corners_(corners) {
  const auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (!positive(config.wheel_base_m)) {
    throw std::invalid_argument("ballblaster: the wheel base b must be positive and finite, found " +
                                std::to_string(config.wheel_base_m));
  }
  if (!(config.k >= 0.0) || !std::isfinite(config.k) || !positive(config.k_unit_m)) {
    throw std::invalid_argument("ballblaster: k must be non-negative and its unit positive, found k " +
                                std::to_string(config.k) + " in units of " + std::to_string(config.k_unit_m) + " m");
  }
  if (!positive(config.max_travel_m)) {
    throw std::invalid_argument("ballblaster: the largest wheel travel must be positive and finite, found " +
                                std::to_string(config.max_travel_m));
  }
  if (!positive(config.gate_chi2) || !(config.ambiguity_margin_chi2 >= 0.0) ||
      !std::isfinite(config.ambiguity_margin_chi2) || !positive(config.healthy_std_xy_m) ||
      !positive(config.healthy_std_theta_rad)) {
    throw std::invalid_argument("ballblaster: the gate and the health limits must be positive and finite");
  }
  for (const auto& c : corners) {
    if (!c.position.allFinite()) {
      throw std::invalid_argument("ballblaster: the " + std::string(to_string(c.colour)) + " goal's " +
                                  std::string(to_string(c.side)) + " corner is not finite");
    }
  }
}

FilterOutcome BallBlasterEkf::reset(const PoseEstimate& start) {
  const Eigen::Vector3d x(start.pose.x_m, start.pose.y_m, start.pose.theta_rad);
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> p(start.covariance.data());
  if (!x.allFinite() || !p.allFinite()) return FilterOutcome::non_finite;
  if (!positive_definite(Eigen::Matrix3d(p))) return FilterOutcome::bad_covariance;
  x_ = x;
  x_(2) = hal::wrap_angle(x_(2));
  p_ = p;
  started_ = true;
  counters_ = {};
  return FilterOutcome::accepted;
}

// 5.1.
FilterOutcome BallBlasterEkf::predict(const WheelTravel& travel) {
  if (!started_) {
    count(FilterOutcome::not_started);
    return FilterOutcome::not_started;
  }
  if (!std::isfinite(travel.right_m) || !std::isfinite(travel.left_m)) {
    count(FilterOutcome::non_finite);
    return FilterOutcome::non_finite;
  }
  if (std::abs(travel.right_m) > config_.max_travel_m || std::abs(travel.left_m) > config_.max_travel_m) {
    count(FilterOutcome::implausible);
    return FilterOutcome::implausible;
  }
  const double b = config_.wheel_base_m;
  const double ds = (travel.right_m + travel.left_m) / 2.0;
  const double dtheta = (travel.right_m - travel.left_m) / b;
  const MidStepMotion m = midstep_motion(x_(2), ds, 0.0, dtheta);
  // A = d(ds, 0, dtheta) / d(ds_r, ds_l), so grad_delta f = Fb A.
  Eigen::Matrix<double, 3, 2> a;
  a << 0.5, 0.5,  //
      0.0, 0.0,   //
      1.0 / b, -1.0 / b;
  const Eigen::Matrix<double, 3, 2> fd = m.fb * a;
  const double k_m = config_.k_m();
  const Eigen::Vector2d sigma_delta(k_m * std::abs(travel.right_m), k_m * std::abs(travel.left_m));
  const Eigen::Matrix3d p = m.fp * p_ * m.fp.transpose() + fd * sigma_delta.asDiagonal() * fd.transpose();
  const Eigen::Vector3d x = x_ + m.step;
  if (!p.allFinite() || !x.allFinite()) {  // a travel of 1e300: never committed
    count(FilterOutcome::non_finite);
    return FilterOutcome::non_finite;
  }
  p_ = p;
  x_ = x;
  x_(2) = hal::wrap_angle(x_(2));
  ++counters_.predictions;
  return FilterOutcome::accepted;
}

// 5.2.2.
CornerPrediction BallBlasterEkf::predict_corner(std::size_t corner) const {
  const Eigen::Vector2d& w = corners_[corner].position;
  const double c = std::cos(x_(2)), s = std::sin(x_(2));
  const double dx = w(0) - x_(0), dy = w(1) - x_(1);
  CornerPrediction p;
  p.position << dx * c + dy * s, -dx * s + dy * c;
  p.jacobian << -c, -s, -dx * s + dy * c,  //
      s, -c, -dx * c - dy * s;
  p.covariance = p.jacobian * p_ * p.jacobian.transpose();
  return p;
}

// 5.2.3: the closest corner the observation may be, by the Mahalanobis distance of its
// innovation v = p_f - p_C under Sigma_v = Sigma_pred + Sigma_f.
CornerMatch BallBlasterEkf::match(const CornerObservation& o) const {
  CornerMatch best;
  if (!started_) return best;
  if (!o.position.allFinite() || !o.covariance.allFinite()) {
    best.outcome = FilterOutcome::non_finite;
    return best;
  }
  // Sigma_f may be singular (no noise given for one angle); Sigma_v must not be.
  const Eigen::Matrix2d f = o.covariance;
  if (!(f(0, 0) >= 0.0) || !(f(1, 1) >= 0.0) || f.determinant() < -1e-12 * (f(0, 0) * f(1, 1) + 1e-300) ||
      std::abs(f(0, 1) - f(1, 0)) > 1e-9 * (f(0, 0) + f(1, 1))) {
    best.outcome = FilterOutcome::bad_covariance;
    return best;
  }
  best.mahalanobis2 = std::numeric_limits<double>::infinity();
  best.runner_up_mahalanobis2 = std::numeric_limits<double>::infinity();
  bool any = false;
  for (std::size_t i = 0; i < corners_.size(); ++i) {
    if (o.colour && *o.colour != corners_[i].colour) continue;
    if (o.side && *o.side != corners_[i].side) continue;
    const CornerPrediction p = predict_corner(i);
    const Eigen::Vector2d v = o.position - p.position;
    const Eigen::Matrix2d sv = p.covariance + o.covariance;
    if (!positive_definite(sv)) continue;
    const double d2 = v.dot(sv.inverse() * v);  // infinite for an observation at 1e300 m
    if (any && !(d2 < best.mahalanobis2)) {
      best.runner_up_mahalanobis2 = std::min(best.runner_up_mahalanobis2, d2);
      continue;
    }
    best.runner_up_mahalanobis2 = best.mahalanobis2;
    any = true;
    best.corner = i;
    best.mahalanobis2 = d2;
    best.innovation = v;
    best.innovation_covariance = sv;
  }
  if (!any) {
    best.outcome = FilterOutcome::bad_covariance;
    return best;
  }
  // Beyond the report: when a second candidate is nearly as close, the closest one is a
  // guess, and a wrong guess pulls the pose towards a corner half a goal away.
  best.ambiguous = best.mahalanobis2 <= config_.gate_chi2 &&
                   best.runner_up_mahalanobis2 - best.mahalanobis2 < config_.ambiguity_margin_chi2;
  best.outcome =
      best.mahalanobis2 <= config_.gate_chi2 && !best.ambiguous ? FilterOutcome::accepted : FilterOutcome::gated;
  return best;
}

// 5.2.4, as the report writes it: no Joseph form.
CornerMatch BallBlasterEkf::update(const CornerObservation& o) {
  CornerMatch m = match(o);
  if (m.outcome == FilterOutcome::accepted) {
    const Eigen::Matrix<double, 2, 3> h = predict_corner(m.corner).jacobian;
    const Eigen::Matrix<double, 3, 2> k = p_ * h.transpose() * m.innovation_covariance.inverse();
    const Eigen::Vector3d x = x_ + k * m.innovation;
    const Eigen::Matrix3d p = p_ - k * m.innovation_covariance * k.transpose();
    if (x.allFinite() && p.allFinite()) {
      x_ = x;
      x_(2) = hal::wrap_angle(x_(2));
      p_ = p;
    } else {
      m.outcome = FilterOutcome::non_finite;  // an observation of 1e300 m: never committed
    }
  }
  count(m.outcome);
  if (m.ambiguous) ++counters_.ambiguous;
  return m;
}

void BallBlasterEkf::count(FilterOutcome outcome) {
  switch (outcome) {
    case FilterOutcome::accepted:
      ++counters_.accepted;
      counters_.consecutive_rejections = 0;
      return;
    case FilterOutcome::gated:
      ++counters_.gated;
      break;
    default:
      ++counters_.refused;
      break;
  }
  ++counters_.consecutive_rejections;
}

PoseEstimate BallBlasterEkf::estimate() const {
  PoseEstimate e;
  e.pose = {x_(0), x_(1), x_(2)};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) e.covariance[static_cast<std::size_t>(r * 3 + c)] = p_(r, c);
  return e;
}

FilterHealth BallBlasterEkf::health() const {
  if (!started_) return {hal::HealthState::failed, "not started"};
  if (!x_.allFinite() || !p_.allFinite()) return {hal::HealthState::failed, "state not finite"};
  if (!(p_(0, 0) > 0.0) || !(p_(1, 1) > 0.0) || !(p_(2, 2) > 0.0)) {
    return {hal::HealthState::failed, "covariance lost its definiteness (no Joseph form)"};
  }
  const double xy = std::sqrt(std::max(p_(0, 0), p_(1, 1)));
  if (xy > config_.healthy_std_xy_m) return {hal::HealthState::degraded, "position uncertain"};
  if (std::sqrt(p_(2, 2)) > config_.healthy_std_theta_rad) return {hal::HealthState::degraded, "heading uncertain"};
  if (counters_.consecutive_rejections >= config_.degraded_after_rejections) {
    return {hal::HealthState::degraded, "observations discarded in a row"};
  }
  return {hal::HealthState::ok, "tracking"};
}

}  // namespace touchline::localization
