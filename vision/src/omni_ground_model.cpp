#include "touchline/vision/omni_ground_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <string>

namespace touchline::vision {

namespace {

constexpr double kRightAngle = std::numbers::pi / 2.0;

std::string num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

// The ray's angle from the downward axis at pixel radius r of the ring, by the mirror
// model itself. The radius is kept a hair inside the ring: hal::unproject refuses its
// edges when the pixel's offset rounds to just outside them.
double model_angle(const hal::OmniIntrinsics& k, double r) {
  const double eps = 1e-9 * std::max(1.0, k.outer_radius_px);
  const double rr = std::clamp(r, k.inner_radius_px + eps, k.outer_radius_px - eps);
  const auto ray = hal::unproject(k, {k.cx + rr, k.cy});
  if (!ray) throw std::invalid_argument("omni ground model: the mirror model gives no ray at radius " + num(r) + " px");
  return std::atan2(std::hypot((*ray)[0], (*ray)[1]), (*ray)[2]);
}

}  // namespace

OmniGroundModel::OmniGroundModel(const hal::OmniIntrinsics& k, double viewpoint_height_m, double step_px)
    : cx_(k.cx), cy_(k.cy), height_m_(viewpoint_height_m), inner_px_(k.inner_radius_px) {
  if (!(viewpoint_height_m > 0.0) || !std::isfinite(viewpoint_height_m)) {
    throw std::invalid_argument("omni ground model: the viewpoint's height must be positive and finite, found " +
                                num(viewpoint_height_m) + " m");
  }
  if (!(step_px > 0.0) || !std::isfinite(step_px)) {
    throw std::invalid_argument("omni ground model: the table step must be positive, found " + num(step_px) + " px");
  }
  if (!(k.inner_radius_px >= 0.0) || !(k.outer_radius_px > k.inner_radius_px) || !std::isfinite(k.outer_radius_px) ||
      !std::isfinite(k.cx) || !std::isfinite(k.cy)) {
    throw std::invalid_argument("omni ground model: the mirror's ring must have 0 <= inner < outer radius, found " +
                                num(k.inner_radius_px) + " to " + num(k.outer_radius_px) + " px");
  }
  if (k.kind == hal::MirrorKind::unified && !(k.gamma > 0.0)) {
    throw std::invalid_argument("omni ground model: the unified model's gamma must be positive, found " + num(k.gamma));
  }
  if (k.kind == hal::MirrorKind::traced && k.traced_angle_rad.size() < 2) {
    throw std::invalid_argument("omni ground model: the traced mirror has no angle table");
  }

  const double inner_angle = model_angle(k, k.inner_radius_px);
  if (!(inner_angle < kRightAngle)) {
    throw std::invalid_argument("omni ground model: the ring's inner edge (" + num(k.inner_radius_px) +
                                " px) already looks at or above the horizon; no pixel sees the floor");
  }
  // Where the ring stops seeing the floor: the rim, or the horizon found by bisection
  // (theta increases with r over the ring, checked below on the table).
  if (model_angle(k, k.outer_radius_px) < kRightAngle) {
    limit_px_ = k.outer_radius_px;
  } else {
    horizon_in_ring_ = true;
    double lo = k.inner_radius_px, hi = k.outer_radius_px;
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      (model_angle(k, mid) < kRightAngle ? lo : hi) = mid;
    }
    limit_px_ = hi;
  }

  // theta at an even step in r from the inner edge to the limit, both ends included.
  const auto n = static_cast<std::size_t>(std::ceil((limit_px_ - inner_px_) / step_px)) + 1;
  const std::size_t count = std::max<std::size_t>(n, 2);
  step_px_ = (limit_px_ - inner_px_) / static_cast<double>(count - 1);
  angle_by_radius_.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    angle_by_radius_[i] = model_angle(k, inner_px_ + static_cast<double>(i) * step_px_);
  }
  if (horizon_in_ring_) angle_by_radius_.back() = kRightAngle;
  for (std::size_t i = 1; i < count; ++i) {
    if (!(angle_by_radius_[i] > angle_by_radius_[i - 1])) {
      throw std::invalid_argument("omni ground model: the ray's angle does not increase with the radius at " +
                                  num(inner_px_ + static_cast<double>(i) * step_px_) +
                                  " px (the mirror folds the image back there)");
    }
  }

  // The inverse: r at an even step in theta, twice as fine, by walking the forward table
  // (whose linear pieces it inverts exactly at its knots).
  const std::size_t m = 2 * count;
  const double a0 = angle_by_radius_.front(), a1 = angle_by_radius_.back();
  angle_step_ = (a1 - a0) / static_cast<double>(m - 1);
  radius_by_angle_.resize(m);
  std::size_t i = 0;
  for (std::size_t j = 0; j < m; ++j) {
    const double a = std::min(a0 + static_cast<double>(j) * angle_step_, a1);
    while (i + 2 < count && angle_by_radius_[i + 1] < a) ++i;
    const double f = (a - angle_by_radius_[i]) / (angle_by_radius_[i + 1] - angle_by_radius_[i]);
    radius_by_angle_[j] = inner_px_ + (static_cast<double>(i) + std::clamp(f, 0.0, 1.0)) * step_px_;
  }
}

double OmniGroundModel::min_distance_m() const { return height_m_ * std::tan(angle_by_radius_.front()); }

std::optional<double> OmniGroundModel::ray_angle_rad(double radius_px) const {
  if (!(radius_px >= inner_px_ && radius_px < limit_px_)) return std::nullopt;  // NaN too
  const double x = (radius_px - inner_px_) / step_px_;
  const std::size_t i = std::min(static_cast<std::size_t>(x), angle_by_radius_.size() - 2);
  const double f = x - static_cast<double>(i);
  return angle_by_radius_[i] + f * (angle_by_radius_[i + 1] - angle_by_radius_[i]);
}

std::optional<double> OmniGroundModel::distance_m(double radius_px) const {
  const auto a = ray_angle_rad(radius_px);
  if (!a || !(*a < kRightAngle)) return std::nullopt;
  const double d = height_m_ * std::tan(*a);
  if (!std::isfinite(d)) return std::nullopt;
  return d;
}

std::optional<double> OmniGroundModel::radius_px(double distance_m) const {
  if (!(distance_m >= 0.0) || !std::isfinite(distance_m)) return std::nullopt;
  const double a = std::atan(distance_m / height_m_);
  const double a0 = angle_by_radius_.front();
  if (!(a >= a0 && a < angle_by_radius_.back())) return std::nullopt;
  const double y = (a - a0) / angle_step_;
  const std::size_t j = std::min(static_cast<std::size_t>(y), radius_by_angle_.size() - 2);
  const double f = y - static_cast<double>(j);
  const double r = radius_by_angle_[j] + f * (radius_by_angle_[j + 1] - radius_by_angle_[j]);
  if (!(r < limit_px_)) return std::nullopt;
  return r;
}

std::optional<std::array<double, 2>> OmniGroundModel::floor_point(const hal::Pixel& pixel) const {
  const double dx = pixel[0] - cx_, dy = pixel[1] - cy_;
  const double r = std::hypot(dx, dy);
  const auto d = distance_m(r);
  if (!d || !(r > 0.0)) return std::nullopt;
  return std::array<double, 2>{*d * dx / r, *d * dy / r};
}

}  // namespace touchline::vision
