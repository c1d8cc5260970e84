#include "touchline/hal/camera_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace touchline::hal {

CameraIntrinsics CameraIntrinsics::from_fov(int width, int height, double horizontal_fov_rad) {
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  k.fx = (static_cast<double>(width) / 2.0) / std::tan(horizontal_fov_rad / 2.0);
  k.fy = k.fx;
  k.cx = (static_cast<double>(width) - 1.0) / 2.0;
  k.cy = (static_cast<double>(height) - 1.0) / 2.0;
  return k;
}

std::array<double, 2> distort(const CameraIntrinsics& k, const std::array<double, 2>& xy) {
  const double x = xy[0], y = xy[1];
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
  return {x * radial + 2.0 * k.p1 * x * y + k.p2 * (r2 + 2.0 * x * x),
          y * radial + k.p1 * (r2 + 2.0 * y * y) + 2.0 * k.p2 * x * y};
}

std::optional<Pixel> project(const CameraIntrinsics& k, const Vec3& p) {
  if (!(p[2] > 1e-9)) return std::nullopt;
  const auto d = distort(k, {p[0] / p[2], p[1] / p[2]});
  return Pixel{k.fx * d[0] + k.cx, k.fy * d[1] + k.cy};
}

std::array<double, 2> unproject(const CameraIntrinsics& k, const Pixel& pixel) {
  const double xd = (pixel[0] - k.cx) / k.fx;
  const double yd = (pixel[1] - k.cy) / k.fy;
  double x = xd;
  double y = yd;
  for (int i = 0; i < 20; ++i) {  // x' = (x'' - tangential(x')) / radial(x'), OpenCV's iteration
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
    const double tx = 2.0 * k.p1 * x * y + k.p2 * (r2 + 2.0 * x * x);
    const double ty = k.p1 * (r2 + 2.0 * y * y) + 2.0 * k.p2 * x * y;
    x = (xd - tx) / radial;
    y = (yd - ty) / radial;
  }
  return {x, y};
}

namespace {
// A traced mirror's pixel radius for a ray at `angle` from the downward axis, by
// inverting the (increasing) table; nullopt outside it.
std::optional<double> traced_radius(const OmniIntrinsics& k, double angle) {
  const auto& t = k.traced_angle_rad;
  const auto first = static_cast<std::size_t>(std::ceil(k.inner_radius_px / OmniIntrinsics::kTraceStepPx));
  if (t.size() < 2 || first >= t.size() - 1 || angle < t[first] || angle > t.back()) return std::nullopt;
  const auto it = std::lower_bound(t.begin() + static_cast<std::ptrdiff_t>(first), t.end(), angle);
  const auto hi = static_cast<std::size_t>(std::max<std::ptrdiff_t>(it - t.begin(), 1));
  const std::size_t lo = hi - 1;
  const double f = t[hi] > t[lo] ? (angle - t[lo]) / (t[hi] - t[lo]) : 0.0;
  return (static_cast<double>(lo) + f) * OmniIntrinsics::kTraceStepPx;
}

double traced_angle(const OmniIntrinsics& k, double radius_px) {
  const double x = radius_px / OmniIntrinsics::kTraceStepPx;
  const auto lo = std::min(static_cast<std::size_t>(x), k.traced_angle_rad.size() - 2);
  const double f = x - static_cast<double>(lo);
  return k.traced_angle_rad[lo] + f * (k.traced_angle_rad[lo + 1] - k.traced_angle_rad[lo]);
}
}  // namespace

OmniIntrinsics OmniIntrinsics::cone(int width, int height, const ConeMirror& m) {
  if (!(m.half_angle_rad > 0.0 && m.half_angle_rad < std::numbers::pi / 2) || !(m.distance_m > 0.0) ||
      !(m.radius_m > m.tip_radius_m) || !(m.tip_radius_m >= 0.0)) {
    throw std::invalid_argument("cone mirror: the angle must be between 0 and 90 degrees, the distance positive, "
                                "and the rim beyond the tip");
  }
  // The profile, height above the lens against the distance from the axis: a paraboloid
  // z = d + r^2 / (2 p) up to the tip radius, then the cone, meeting it with the same
  // height and slope (p = r_t tan(alpha)).
  const double slope = 1.0 / std::tan(m.half_angle_rad);
  const double rt = m.tip_radius_m;
  const double p = rt * std::tan(m.half_angle_rad);
  const double zt = m.distance_m + rt * slope / 2.0;  // height where tip and cone meet
  auto height_at = [&](double r) { return rt > 0.0 && r <= rt ? m.distance_m + r * r / (2.0 * p) : zt + (r - rt) * slope; };
  auto slope_at = [&](double r) { return rt > 0.0 && r <= rt ? r / p : slope; };
  if (!(m.distance_m > rt * slope / 2.0)) throw std::invalid_argument("cone mirror: the tip reaches below the lens");

  // The angle from the downward axis of the ray that a camera ray at beta from the
  // upward axis becomes at the mirror; nullopt when it misses the mirror.
  auto reflected = [&](double beta) -> std::optional<double> {
    const double sb = std::sin(beta), cb = std::cos(beta);
    double t = 0.0;
    if (rt > 0.0 && sb > 1e-12) {  // the tip: (sb^2 / 2p) t^2 - cb t + d = 0, nearer root
      const double a = sb * sb / (2.0 * p);
      const double disc = cb * cb - 4.0 * a * m.distance_m;
      if (disc >= 0.0) t = (cb - std::sqrt(disc)) / (2.0 * a);
    } else if (sb <= 1e-12) {
      t = m.distance_m;
    }
    if (t <= 0.0 || t * sb > rt) {  // the cone: t cb = zt + (t sb - rt) slope
      const double denom = cb - sb * slope;
      if (!(denom > 0.0)) return std::nullopt;
      t = (zt - rt * slope) / denom;
    }
    const double r = t * sb;
    if (r > m.radius_m * (1.0 + 1e-9)) return std::nullopt;
    const double ms = slope_at(r);
    const double nn = std::sqrt(1.0 + ms * ms);
    const double nr = ms / nn, nz = -1.0 / nn;  // the surface's normal, toward the camera
    const double dn = sb * nr + cb * nz;
    const double out_r = sb - 2.0 * dn * nr;
    const double out_z = cb - 2.0 * dn * nz;
    return std::atan2(out_r, -out_z);
  };

  OmniIntrinsics k;
  k.width = width;
  k.height = height;
  k.cx = width / 2.0;
  k.cy = height / 2.0;
  k.kind = MirrorKind::traced;
  k.outer_radius_px = std::min(width, height) / 2.0 - 2.0;
  const double tan_rim = m.radius_m / height_at(m.radius_m);
  k.gamma = k.outer_radius_px / tan_rim;  // the camera's focal length, pixels
  const double tip_px = rt > 0.0 ? k.gamma * rt / height_at(rt) : 0.0;
  k.inner_radius_px = std::max(tip_px, 0.05 * k.outer_radius_px);
  const auto n = static_cast<std::size_t>(std::ceil(k.outer_radius_px / kTraceStepPx)) + 2;
  k.traced_angle_rad.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double beta = std::atan(static_cast<double>(i) * kTraceStepPx / k.gamma);
    const auto a = reflected(beta);
    // Beyond the rim (the last two entries) the camera sees past the mirror: continue
    // the table's slope so that interpolation at the rim stays defined.
    k.traced_angle_rad[i] = a ? *a : 2.0 * k.traced_angle_rad[i - 1] - k.traced_angle_rad[i - 2];
  }
  const auto first = static_cast<std::size_t>(k.inner_radius_px / kTraceStepPx);
  for (std::size_t i = first + 1; i < n; ++i) {
    if (!(k.traced_angle_rad[i] > k.traced_angle_rad[i - 1])) {
      throw std::invalid_argument("cone mirror: the image folds back on itself (choose another angle or tip)");
    }
  }
  return k;
}

std::optional<Pixel> project(const OmniIntrinsics& k, const Vec3& p) {
  if (k.kind == MirrorKind::traced) {
    const double h = std::sqrt(p[0] * p[0] + p[1] * p[1]);
    if (!(h > 1e-12)) return std::nullopt;
    const auto radius = traced_radius(k, std::atan2(h, p[2]));
    if (!radius || *radius < k.inner_radius_px || *radius > k.outer_radius_px) return std::nullopt;
    return Pixel{k.cx + *radius * p[0] / h, k.cy + *radius * p[1] / h};
  }
  const double n = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
  if (!(n > 1e-12)) return std::nullopt;
  const double denom = p[2] / n + k.xi;
  if (!(denom > 1e-9)) return std::nullopt;  // beyond what the mirror can show
  const Pixel px{k.gamma * (p[0] / n) / denom + k.cx, k.gamma * (p[1] / n) / denom + k.cy};
  const double r = std::sqrt((px[0] - k.cx) * (px[0] - k.cx) + (px[1] - k.cy) * (px[1] - k.cy));
  if (r < k.inner_radius_px || r > k.outer_radius_px) return std::nullopt;
  return px;
}

std::optional<Vec3> unproject(const OmniIntrinsics& k, const Pixel& pixel) {
  const double dx = pixel[0] - k.cx;
  const double dy = pixel[1] - k.cy;
  const double r = std::sqrt(dx * dx + dy * dy);
  // A pixel on a ring's edge is on the mirror, whichever way its radius rounded.
  constexpr double kEdgePx = 1e-9;
  if (r < k.inner_radius_px - kEdgePx || r > k.outer_radius_px + kEdgePx) return std::nullopt;
  if (k.kind == MirrorKind::traced) {
    const double a = traced_angle(k, r);
    return Vec3{std::sin(a) * dx / r, std::sin(a) * dy / r, std::cos(a)};
  }
  const double x = dx / k.gamma;
  const double y = dy / k.gamma;
  const double r2 = x * x + y * y;
  const double root = 1.0 + (1.0 - k.xi * k.xi) * r2;
  if (root < 0.0) return std::nullopt;
  const double factor = (k.xi + std::sqrt(root)) / (r2 + 1.0);  // the lift onto the unit sphere
  return Vec3{factor * x, factor * y, factor - k.xi};
}

}  // namespace touchline::hal
