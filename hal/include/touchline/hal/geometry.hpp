#pragma once
// The planar pose shared by the simulated world, odometry and localization.
// Field frame: x along the field's length, y to the left, theta counter-clockwise from
// +x, in (-pi, pi]. Centre of the field is the origin.

#include <cmath>
#include <numbers>

namespace touchline::hal {

// Wraps an angle to (-pi, pi].
inline double wrap_angle(double a) {
  a = std::remainder(a, 2.0 * std::numbers::pi);  // [-pi, pi]
  return a <= -std::numbers::pi ? a + 2.0 * std::numbers::pi : a;
}

constexpr double deg_to_rad(double d) { return d * std::numbers::pi / 180.0; }
constexpr double rad_to_deg(double r) { return r * 180.0 / std::numbers::pi; }

struct Pose2 {
  double x_m = 0.0;
  double y_m = 0.0;
  double theta_rad = 0.0;

  friend bool operator==(const Pose2&, const Pose2&) = default;
};

// `a` followed by the motion `delta` expressed in a's frame.
inline Pose2 compose(const Pose2& a, const Pose2& delta) {
  const double c = std::cos(a.theta_rad);
  const double s = std::sin(a.theta_rad);
  return {a.x_m + c * delta.x_m - s * delta.y_m, a.y_m + s * delta.x_m + c * delta.y_m,
          wrap_angle(a.theta_rad + delta.theta_rad)};
}

// The motion that undoes `a`: compose(a, inverse(a)) is the identity.
inline Pose2 inverse(const Pose2& a) {
  const double c = std::cos(a.theta_rad);
  const double s = std::sin(a.theta_rad);
  return {-c * a.x_m - s * a.y_m, s * a.x_m - c * a.y_m, wrap_angle(-a.theta_rad)};
}

}  // namespace touchline::hal
