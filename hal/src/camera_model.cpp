#include "touchline/hal/camera_model.hpp"

#include <cmath>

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

std::optional<Pixel> project(const CameraIntrinsics& k, const Vec3& p) {
  if (!(p[2] > 1e-9)) return std::nullopt;
  const double x = p[0] / p[2];
  const double y = p[1] / p[2];
  const double r2 = x * x + y * y;
  const double d = 1.0 + k.k1 * r2 + k.k2 * r2 * r2;
  return Pixel{k.fx * x * d + k.cx, k.fy * y * d + k.cy};
}

std::array<double, 2> unproject(const CameraIntrinsics& k, const Pixel& pixel) {
  const double xd = (pixel[0] - k.cx) / k.fx;
  const double yd = (pixel[1] - k.cy) / k.fy;
  double x = xd;
  double y = yd;
  for (int i = 0; i < 20; ++i) {
    const double r2 = x * x + y * y;
    const double d = 1.0 + k.k1 * r2 + k.k2 * r2 * r2;
    x = xd / d;
    y = yd / d;
  }
  return {x, y};
}

std::optional<Pixel> project(const OmniIntrinsics& k, const Vec3& p) {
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
  if (r < k.inner_radius_px || r > k.outer_radius_px) return std::nullopt;
  const double x = dx / k.gamma;
  const double y = dy / k.gamma;
  const double r2 = x * x + y * y;
  const double root = 1.0 + (1.0 - k.xi * k.xi) * r2;
  if (root < 0.0) return std::nullopt;
  const double factor = (k.xi + std::sqrt(root)) / (r2 + 1.0);  // the lift onto the unit sphere
  return Vec3{factor * x, factor * y, factor - k.xi};
}

}  // namespace touchline::hal
