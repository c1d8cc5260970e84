#include "touchline/localization/landmark_pair_fix.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace touchline::localization {

namespace {

using Vec4 = Eigen::Matrix<double, 4, 1>;

// (x, y, theta) from the measured (range_a, bearing_a, range_b, bearing_b).
Eigen::Vector3d solve(const RangeBearingMeasurement& a, const RangeBearingMeasurement& b, const Vec4& z) {
  const Eigen::Vector2d seen_a(z(0) * std::cos(z(1)), z(0) * std::sin(z(1)));
  const Eigen::Vector2d seen_b(z(2) * std::cos(z(3)), z(2) * std::sin(z(3)));
  const Eigen::Vector2d at_a(a.landmark_x_m, a.landmark_y_m), at_b(b.landmark_x_m, b.landmark_y_m);
  const Eigen::Vector2d known = at_b - at_a, seen = seen_b - seen_a;
  const double theta = hal::wrap_angle(std::atan2(known.y(), known.x()) - std::atan2(seen.y(), seen.x()));
  const double c = std::cos(theta), s = std::sin(theta);
  const auto turned = [&](const Eigen::Vector2d& v) { return Eigen::Vector2d(c * v.x() - s * v.y(), s * v.x() + c * v.y()); };
  const Eigen::Vector2d p = 0.5 * ((at_a - turned(seen_a)) + (at_b - turned(seen_b)));
  return {p.x(), p.y(), theta};
}

bool finite(const RangeBearingMeasurement& m) {
  return std::isfinite(m.landmark_x_m) && std::isfinite(m.landmark_y_m) && std::isfinite(m.range_m) &&
         std::isfinite(m.bearing_rad) && std::all_of(m.covariance.begin(), m.covariance.end(), [](double v) {
           return std::isfinite(v);
         });
}

bool positive_definite(const std::array<double, 4>& c) {
  return c[0] > 0.0 && c[3] > 0.0 && std::abs(c[1] - c[2]) <= 1e-12 * std::max(c[0], c[3]) &&
         c[0] * c[3] - c[1] * c[2] > 0.0;
}

}  // namespace

PoseFix landmark_pair_fix(const RangeBearingMeasurement& a, const RangeBearingMeasurement& b,
                          const LandmarkPairConfig& config) {
  const hal::Timestamp stamp = std::max(a.stamp, b.stamp);
  if (!finite(a) || !finite(b) || !(a.range_m > 0.0) || !(b.range_m > 0.0) || !positive_definite(a.covariance) ||
      !positive_definite(b.covariance)) {
    return invalid_fix(FixMethod::landmark_pair, FixStatus::bad_measurement, stamp, 2);
  }
  const double baseline = std::hypot(b.landmark_x_m - a.landmark_x_m, b.landmark_y_m - a.landmark_y_m);
  if (!(baseline >= config.min_baseline_m)) {
    return invalid_fix(FixMethod::landmark_pair, FixStatus::landmarks_too_close, stamp, 2);
  }
  const Vec4 z(a.range_m, a.bearing_rad, b.range_m, b.bearing_rad);
  const Eigen::Vector3d x = solve(a, b, z);
  // Jacobian by central differences, steps scaled to each measurement's own spread.
  Eigen::Matrix<double, 3, 4> j;
  Eigen::Matrix4d r = Eigen::Matrix4d::Zero();
  r.block<2, 2>(0, 0) << a.covariance[0], a.covariance[1], a.covariance[2], a.covariance[3];
  r.block<2, 2>(2, 2) << b.covariance[0], b.covariance[1], b.covariance[2], b.covariance[3];
  for (int k = 0; k < 4; ++k) {
    const double h = 1e-3 * std::sqrt(r(k, k));
    Vec4 up = z, down = z;
    up(k) += h;
    down(k) -= h;
    Eigen::Vector3d d = solve(a, b, up) - solve(a, b, down);
    d(2) = hal::wrap_angle(d(2));
    j.col(k) = d / (2.0 * h);
  }
  const Eigen::Matrix3d p = j * r * j.transpose();
  const Eigen::Matrix3d sym = 0.5 * (p + p.transpose());
  if (!sym.allFinite() || Eigen::LLT<Eigen::Matrix3d>(sym).info() != Eigen::Success) {
    return invalid_fix(FixMethod::landmark_pair, FixStatus::ill_conditioned, stamp, 2);
  }
  PoseFix f;
  f.estimate.pose = {x(0), x(1), x(2)};
  set_covariance(f.estimate, sym);
  f.method = FixMethod::landmark_pair;
  f.status = FixStatus::ok;
  f.landmarks = 2;
  f.stamp = stamp;
  return f;
}

}  // namespace touchline::localization
