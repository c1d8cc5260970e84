#include "touchline/localization/sanbot.hpp"

#include <cmath>
#include <numbers>

namespace touchline::localization {

namespace {
bool finite_std(double s) { return std::isfinite(s) && s >= 0.0; }
}  // namespace

PoseFix sanbot_fix(const CodedLandmarkPose& landmark, const CodeSighting& s, hal::Timestamp stamp) {
  constexpr FixMethod kMethod = FixMethod::sanbot;
  if (!landmark.center.allFinite() || !std::isfinite(landmark.facing_rad) || !finite_std(landmark.center_std_m) ||
      !finite_std(landmark.facing_std_rad) || !std::isfinite(s.range_m) ||
      !(s.range_m > 0.0) || !std::isfinite(s.bearing_rad) || !std::isfinite(s.orientation_rad) ||
      !finite_std(s.range_std_m) || !finite_std(s.bearing_std_rad) || !finite_std(s.orientation_std_rad)) {
    return invalid_fix(kMethod, FixStatus::bad_measurement, stamp, 1);
  }
  // The camera must be on the printed side: the direction from the code to it within 90
  // degrees of the code's facing (a code is unreadable edge-on, and one seen from behind
  // is a misreading).
  const double psi = landmark.facing_rad + s.orientation_rad + s.bearing_rad;  // code to camera
  if (!(std::abs(hal::wrap_angle(psi - landmark.facing_rad)) < std::numbers::pi / 2.0)) {
    return invalid_fix(kMethod, FixStatus::code_seen_from_behind, stamp, 1);
  }
  const double c = std::cos(psi);
  const double sn = std::sin(psi);
  PoseFix f;
  f.method = kMethod;
  f.status = FixStatus::ok;
  f.stamp = stamp;
  f.landmarks = 1;
  f.estimate.pose = {landmark.center.x() + s.range_m * c, landmark.center.y() + s.range_m * sn,
                     hal::wrap_angle(landmark.facing_rad + std::numbers::pi + s.orientation_rad)};  // eq. (7)
  // Jacobian of (x, y, theta) in (r, beta, alpha).
  Eigen::Matrix3d j;
  j << c, -s.range_m * sn, -s.range_m * sn,
       sn, s.range_m * c, s.range_m * c,
       0.0, 0.0, 1.0;
  const Eigen::Vector3d var(s.range_std_m * s.range_std_m, s.bearing_std_rad * s.bearing_std_rad,
                            s.orientation_std_rad * s.orientation_std_rad);
  // Jacobian in the code's pose (x_L, y_L, theta_L): a turn of the code swings the robot
  // round it at the range r.
  Eigen::Matrix3d k;
  k << 1.0, 0.0, -s.range_m * sn,
       0.0, 1.0, s.range_m * c,
       0.0, 0.0, 1.0;
  const Eigen::Vector3d code_var(landmark.center_std_m * landmark.center_std_m,
                                 landmark.center_std_m * landmark.center_std_m,
                                 landmark.facing_std_rad * landmark.facing_std_rad);
  set_covariance(f.estimate, j * var.asDiagonal() * j.transpose() + k * code_var.asDiagonal() * k.transpose());
  return f;
}

std::optional<CodeSighting> sighting_from_image(const CodeImage& im, double side_m) {
  for (double v : {im.focal_px, im.left_edge_px, im.right_edge_px, im.width_px, side_m})
    if (!std::isfinite(v) || !(v > 0.0)) return std::nullopt;
  if (!std::isfinite(im.offset_px)) return std::nullopt;
  const double height_px = 0.5 * (im.left_edge_px + im.right_edge_px);
  const double z = im.focal_px * side_m / height_px;  // eq. (1)
  const double d = im.offset_px * side_m / height_px;  // eq. (3), right of the axis
  CodeSighting s;
  s.range_m = std::hypot(z, d);
  s.bearing_rad = -std::atan2(d, z);  // eq. (4), counter-clockwise
  const double magnitude = std::acos(std::min(1.0, im.width_px / height_px));  // eq. (2)
  s.orientation_rad = im.left_edge_px > im.right_edge_px ? -magnitude : magnitude;
  return s;
}

}  // namespace touchline::localization
