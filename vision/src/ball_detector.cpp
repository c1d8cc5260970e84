#include "touchline/vision/ball_detector.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace touchline::vision {

BallDetector::BallDetector(int width, int height, BallDetectorConfig config)
    : width_(width), height_(height), config_(config) {
  if (width < 1 || height < 1) throw std::invalid_argument("ball detector: an empty frame size");
  visited_.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0);
  stack_.assign(visited_.size(), 0);
}

BallPercept BallDetector::detect(const ClassImage& img, const hal::CameraIntrinsics& k, double pan_rad,
                                 double tilt_rad) {
  if (img.width() != width_ || img.height() != height_) {
    throw std::invalid_argument("ball detector: set up for " + std::to_string(width_) + " x " + std::to_string(height_) +
                                ", given " + std::to_string(img.width()) + " x " + std::to_string(img.height()));
  }
  std::fill(visited_.begin(), visited_.end(), 0);
  const ColourClass ball = config_.ball_class;
  BallPercept best;
  for (int v0 = 0; v0 < height_; ++v0) {
    const ColourClass* row = img.row(v0);
    for (int u0 = 0; u0 < width_; ++u0) {
      const std::size_t start = static_cast<std::size_t>(v0) * width_ + u0;
      if (row[u0] != ball || visited_[start]) continue;
      // Flood fill this blob.
      std::size_t top = 0;
      stack_[top++] = static_cast<std::int32_t>(start);
      visited_[start] = 1;
      double su = 0.0, sv = 0.0;
      int n = 0;
      bool edge = false;
      while (top > 0) {
        const std::int32_t p = stack_[--top];
        const int u = p % width_, v = p / width_;
        su += u;
        sv += v;
        ++n;
        edge = edge || u == 0 || v == 0 || u == width_ - 1 || v == height_ - 1;
        for (int dv = -1; dv <= 1; ++dv)
          for (int du = -1; du <= 1; ++du) {
            const int nu = u + du, nv = v + dv;
            if (nu < 0 || nv < 0 || nu >= width_ || nv >= height_) continue;
            const std::size_t q = static_cast<std::size_t>(nv) * width_ + nu;
            if (visited_[q] || img.row(nv)[nu] != ball) continue;
            visited_[q] = 1;
            stack_[top++] = static_cast<std::int32_t>(q);
          }
      }
      if (n < config_.min_pixels) continue;
      ++best.blobs;
      if (n <= best.pixels) continue;
      best.found = true;
      best.pixels = n;
      best.u = su / n;
      best.v = sv / n;
      best.touches_edge = edge;
    }
  }
  if (!best.found) return best;
  best.radius_px = std::sqrt(best.pixels / std::numbers::pi);
  best.distance_from_size_m = k.fx * config_.ball_radius_m / best.radius_px;

  // The ray through the centre, in the frame of the head's heading (x ahead, y left, z up),
  // as mocks::camera_pose lays the camera's axes out.
  const auto xy = hal::unproject(k, {best.u, best.v});
  const double ct = std::cos(tilt_rad), st = std::sin(tilt_rad);
  // camera x (right) = -left, camera y (down) = -up, camera z = forward.
  const double fwd = ct - xy[1] * (-st);        // along the heading
  const double left = -xy[0];                    // to the left
  const double up = st + xy[1] * (-ct);          // upward
  const double drop = config_.ball_radius_m - config_.camera_height_m;
  if (up < -1e-9 && drop < 0.0) {
    const double t = drop / up;
    const double x = t * fwd, y = t * left;
    best.on_floor = x > 0.0;
    best.distance_m = std::hypot(x, y);
    best.bearing_rad = std::atan2(y, x) + pan_rad;
  }
  return best;
}

}  // namespace touchline::vision
