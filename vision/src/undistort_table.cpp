#include "touchline/vision/undistort_table.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace touchline::vision {

namespace {
// Newton's method for distort(k, x') = target, from the fixed-point estimate of
// hal::unproject; nullopt when it does not converge or the model folds (the Jacobian's
// determinant not positive), where the lens model has no unique inverse.
std::optional<std::array<double, 2>> invert(const hal::CameraIntrinsics& k, const hal::Pixel& pixel) {
  const std::array<double, 2> target{(pixel[0] - k.cx) / k.fx, (pixel[1] - k.cy) / k.fy};
  auto xy = hal::unproject(k, pixel);
  if (!std::isfinite(xy[0]) || !std::isfinite(xy[1])) xy = target;
  for (int i = 0; i < 30; ++i) {
    const double x = xy[0], y = xy[1];
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
    const double dradial = k.k1 + r2 * (2.0 * k.k2 + 3.0 * r2 * k.k3);  // d radial / d r^2
    const auto d = hal::distort(k, xy);
    const double ex = d[0] - target[0], ey = d[1] - target[1];
    const double a = radial + 2.0 * x * x * dradial + 2.0 * k.p1 * y + 6.0 * k.p2 * x;  // d x'' / d x'
    const double b = 2.0 * x * y * dradial + 2.0 * k.p1 * x + 2.0 * k.p2 * y;          // d x'' / d y' = d y'' / d x'
    const double c = radial + 2.0 * y * y * dradial + 6.0 * k.p1 * y + 2.0 * k.p2 * x;  // d y'' / d y'
    const double det = a * c - b * b;
    if (!(det > 1e-9)) return std::nullopt;
    if (std::hypot(ex, ey) < 1e-14) return xy;
    xy = {x - (c * ex - b * ey) / det, y - (a * ey - b * ex) / det};
  }
  const auto d = hal::distort(k, xy);
  if (std::hypot(d[0] - target[0], d[1] - target[1]) < 1e-10) return xy;
  return std::nullopt;
}
}  // namespace

UndistortTable::UndistortTable(const hal::CameraIntrinsics& camera, int step_px) : camera_(camera), step_(step_px) {
  if (camera.width <= 0 || camera.height <= 0 || !(camera.fx > 0.0) || !(camera.fy > 0.0))
    throw std::invalid_argument("undistort table: the camera needs a size and positive focal lengths (found " +
                                std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                                ", fx " + std::to_string(camera.fx) + ", fy " + std::to_string(camera.fy) + ")");
  if (step_px < 1) throw std::invalid_argument("undistort table: step " + std::to_string(step_px) + " px is below 1");
  // Node i sits at pixel (i - 1) step, so that the nodes cover -0.5 .. width - 0.5.
  columns_ = static_cast<int>(std::ceil((camera.width - 0.5) / step_px)) + 2;
  rows_ = static_cast<int>(std::ceil((camera.height - 0.5) / step_px)) + 2;
  table_.resize(static_cast<std::size_t>(columns_) * static_cast<std::size_t>(rows_));
  for (int j = 0; j < rows_; ++j)
    for (int i = 0; i < columns_; ++i) {
      const hal::Pixel p{static_cast<double>((i - 1) * step_px), static_cast<double>((j - 1) * step_px)};
      const auto xy = invert(camera, p);
      if (!xy)
        throw std::invalid_argument("undistort table: the lens model has no unique inverse at pixel (" +
                                    std::to_string(p[0]) + ", " + std::to_string(p[1]) +
                                    "): distortion too strong for this image size");
      table_[static_cast<std::size_t>(j) * columns_ + i] = {static_cast<float>((*xy)[0]), static_cast<float>((*xy)[1])};
    }
}

std::optional<std::array<double, 2>> UndistortTable::ray(const hal::Pixel& pixel) const {
  if (!(pixel[0] >= -0.5 && pixel[0] <= camera_.width - 0.5 && pixel[1] >= -0.5 && pixel[1] <= camera_.height - 0.5))
    return std::nullopt;
  const double fu = pixel[0] / step_ + 1.0, fv = pixel[1] / step_ + 1.0;
  const int i = std::min(static_cast<int>(fu), columns_ - 2), j = std::min(static_cast<int>(fv), rows_ - 2);
  const double a = fu - i, b = fv - j;
  const auto& n00 = table_[static_cast<std::size_t>(j) * columns_ + i];
  const auto& n10 = table_[static_cast<std::size_t>(j) * columns_ + i + 1];
  const auto& n01 = table_[static_cast<std::size_t>(j + 1) * columns_ + i];
  const auto& n11 = table_[static_cast<std::size_t>(j + 1) * columns_ + i + 1];
  std::array<double, 2> out{};
  for (int c = 0; c < 2; ++c)
    out[c] = (1 - b) * ((1 - a) * n00[c] + a * n10[c]) + b * ((1 - a) * n01[c] + a * n11[c]);
  return out;
}

}  // namespace touchline::vision
