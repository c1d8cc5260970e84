#include "touchline/vision/ball_detector.hpp"

#include "touchline/vision/view_geometry.hpp"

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

void BallDetector::check(const ClassImage& img) {
  if (img.width() != width_ || img.height() != height_) {
    throw std::invalid_argument("ball detector: set up for " + std::to_string(width_) + " x " + std::to_string(height_) +
                                ", given " + std::to_string(img.width()) + " x " + std::to_string(img.height()));
  }
  if (++stamp_ == 0) {  // wrapped: old marks would look new
    std::fill(visited_.begin(), visited_.end(), 0);
    stamp_ = 1;
  }
}

// The blob of the ball's class through (u0, v0), if not seen yet; kept when the largest.
void BallDetector::blob_at(const ClassImage& img, int u0, int v0, BallPercept& best) {
  const ColourClass ball = config_.ball_class;
  const std::size_t start = static_cast<std::size_t>(v0) * width_ + u0;
  if (img.row(v0)[u0] != ball || visited_[start] == stamp_) return;
  std::size_t top = 0;
  stack_[top++] = static_cast<std::int32_t>(start);
  visited_[start] = stamp_;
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
        if (visited_[q] == stamp_ || img.row(nv)[nu] != ball) continue;
        visited_[q] = stamp_;
        stack_[top++] = static_cast<std::int32_t>(q);
      }
  }
  if (n < config_.min_pixels) return;
  ++best.blobs;
  if (n <= best.pixels) return;
  best.found = true;
  best.pixels = n;
  best.u = su / n;
  best.v = sv / n;
  best.touches_edge = edge;
}

BallPercept BallDetector::detect(const ClassImage& img, const hal::CameraIntrinsics& k, double pan_rad,
                                 double tilt_rad) {
  check(img);
  BallPercept best;
  for (int v = 0; v < height_; ++v) {
    const ColourClass* row = img.row(v);
    for (int u = 0; u < width_; ++u)
      if (row[u] == config_.ball_class) blob_at(img, u, v, best);
  }
  locate(k, pan_rad, tilt_rad, best);
  return best;
}

BallPercept BallDetector::detect(const ClassImage& img, const hal::CameraIntrinsics& k, double pan_rad, double tilt_rad,
                                 const SampledBlocks& where) {
  check(img);
  BallPercept best;
  for (const std::int32_t b : where.blocks) {
    int u0, v0, u1, v1;
    where.bounds(b, u0, v0, u1, v1);
    for (int v = v0; v < v1; ++v) {
      const ColourClass* row = img.row(v);
      for (int u = u0; u < u1; ++u)
        if (row[u] == config_.ball_class) blob_at(img, u, v, best);
    }
  }
  locate(k, pan_rad, tilt_rad, best);
  return best;
}

void BallDetector::locate(const hal::CameraIntrinsics& k, double pan_rad, double tilt_rad, BallPercept& best) const {
  if (!best.found) return;
  best.radius_px = std::sqrt(best.pixels / std::numbers::pi);
  best.distance_from_size_m = k.fx * config_.ball_radius_m / best.radius_px;

  const HeadRay ray = head_ray(k, {best.u, best.v}, tilt_rad);
  if (const auto p = plane_point(ray, pan_rad, config_.camera_height_m, config_.ball_radius_m)) {
    best.on_floor = true;
    best.distance_m = std::hypot((*p)[0], (*p)[1]);
    best.bearing_rad = ray_bearing(ray, pan_rad);
  }
}

}  // namespace touchline::vision
