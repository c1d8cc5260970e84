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

CodeImage code_image(const std::array<hal::Pixel, 4>& c, const hal::CameraIntrinsics& k) {
  const auto length = [](const hal::Pixel& a, const hal::Pixel& b) { return std::hypot(b[0] - a[0], b[1] - a[1]); };
  CodeImage im;
  im.focal_px = k.fx;
  im.left_edge_px = length(c[0], c[3]);
  im.right_edge_px = length(c[1], c[2]);
  im.width_px = 0.5 * (length(c[0], c[1]) + length(c[3], c[2]));
  // The diagonals top-left to bottom-right and top-right to bottom-left: p + t (q - p).
  const double ax = c[2][0] - c[0][0], ay = c[2][1] - c[0][1];
  const double bx = c[3][0] - c[1][0], by = c[3][1] - c[1][1];
  const double den = ax * by - ay * bx;
  double u = 0.25 * (c[0][0] + c[1][0] + c[2][0] + c[3][0]);
  if (std::abs(den) > 1e-9) {
    const double t = ((c[1][0] - c[0][0]) * by - (c[1][1] - c[0][1]) * bx) / den;
    u = c[0][0] + t * ax;
  }
  im.offset_px = u - k.cx;
  return im;
}

std::optional<CodeSighting> sighting_from_edges(const std::array<hal::Pixel, 4>& c, const hal::CameraIntrinsics& k,
                                                double side_m) {
  if (!(k.fx > 0.0) || !(k.fy > 0.0) || !std::isfinite(side_m) || !(side_m > 0.0)) return std::nullopt;
  // An edge from its top and bottom corners, in the robot's frame (x ahead, y left).
  const auto edge = [&](const hal::Pixel& top, const hal::Pixel& bottom) -> std::optional<Eigen::Vector2d> {
    const double h = std::hypot(bottom[0] - top[0], bottom[1] - top[1]);
    if (!std::isfinite(h) || !(h > 0.0)) return std::nullopt;
    const double z = k.fy * side_m / h;                              // eq. (1)
    const double right = (0.5 * (top[0] + bottom[0]) - k.cx) * z / k.fx;  // eq. (3)
    return Eigen::Vector2d(z, -right);
  };
  const auto left = edge(c[0], c[3]);
  const auto right = edge(c[1], c[2]);
  if (!left || !right) return std::nullopt;
  const Eigen::Vector2d centre = 0.5 * (*left + *right);
  const Eigen::Vector2d across = *right - *left;  // the viewer's right along the code
  if (!centre.allFinite() || !(centre.x() > 0.0) || !(across.norm() > 0.0)) return std::nullopt;
  CodeSighting s;
  s.range_m = centre.norm();
  s.bearing_rad = std::atan2(centre.y(), centre.x());
  // The code faces the viewer's right turned clockwise by 90 degrees; alpha is from the
  // direction into the code (facing + pi) to the optical axis (0 here).
  const double facing = std::atan2(across.y(), across.x()) - std::numbers::pi / 2.0;
  s.orientation_rad = hal::wrap_angle(-facing - std::numbers::pi);
  return s;
}

}  // namespace touchline::localization
