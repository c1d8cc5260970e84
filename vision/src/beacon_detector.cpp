#include "touchline/vision/beacon_detector.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace touchline::vision {

namespace {
struct GreyLuma {
  const std::uint8_t* data;
  std::size_t stride;
  int operator()(int u, int v) const { return data[static_cast<std::size_t>(v) * stride + static_cast<std::size_t>(u)]; }
};
struct YuyvLuma {
  const YuyvView& frame;
  int operator()(int u, int v) const { return frame.row(v)[static_cast<std::size_t>(u) * 2]; }
};
}  // namespace

BeaconDetector::BeaconDetector(int width, int height, BeaconDetectorConfig config)
    : width_(width), height_(height), config_(config) {
  if (width <= 0 || height <= 0)
    throw std::invalid_argument("beacon detector: frame size " + std::to_string(width) + "x" + std::to_string(height) +
                                " is not positive");
  if (config.threshold < 1 || config.threshold > 255 || config.min_area_px < 1 ||
      config.max_area_px < config.min_area_px || config.halo_px < 1 || config.max_spots == 0)
    throw std::invalid_argument(
        "beacon detector: configuration out of range (expected 1 <= threshold <= 255, 1 <= min_area_px <= "
        "max_area_px, halo_px >= 1, max_spots >= 1)");
  const std::size_t pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  labels_.assign(pixels, 0);
  // 4-connected labelling gives at most one provisional label per two pixels (a checkerboard).
  parent_.assign(pixels / 2 + 2, 0);
  components_.resize(pixels / 2 + 2);
}

int BeaconDetector::find(int label) {
  while (parent_[static_cast<std::size_t>(label)] != label) {
    auto& p = parent_[static_cast<std::size_t>(label)];
    p = parent_[static_cast<std::size_t>(p)];  // path halving
    label = p;
  }
  return label;
}

BeaconResult BeaconDetector::detect_grey(const std::uint8_t* luma, std::size_t stride, std::span<BeaconSpot> out) {
  return run(GreyLuma{luma, stride}, out);
}

BeaconResult BeaconDetector::detect(const YuyvView& frame, std::span<BeaconSpot> out) {
  if (frame.width() != width_ || frame.height() != height_) return {};
  return run(YuyvLuma{frame}, out);
}

template <typename Luma>
BeaconResult BeaconDetector::run(const Luma& luma, std::span<BeaconSpot> out) {
  // Pass 1: provisional labels, equivalences in the union-find.
  int next = 1;
  for (int v = 0; v < height_; ++v) {
    std::int32_t* row = labels_.data() + static_cast<std::size_t>(v) * width_;
    const std::int32_t* up = v > 0 ? row - width_ : nullptr;
    for (int u = 0; u < width_; ++u) {
      if (luma(u, v) < config_.threshold) {
        row[u] = 0;
        continue;
      }
      const int left = u > 0 ? row[u - 1] : 0;
      const int above = up != nullptr ? up[u] : 0;
      if (left == 0 && above == 0) {
        parent_[static_cast<std::size_t>(next)] = next;
        row[u] = next++;
      } else if (left == 0 || above == 0) {
        row[u] = std::max(left, above);
      } else {
        const int a = find(left), b = find(above);
        row[u] = std::min(a, b);
        parent_[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
      }
    }
  }
  // Pass 2: each component's box, area and peak, kept at its root.
  for (int l = 1; l < next; ++l) components_[static_cast<std::size_t>(l)] = {width_, -1, height_, -1, 0, 0};
  for (int v = 0; v < height_; ++v) {
    const std::int32_t* row = labels_.data() + static_cast<std::size_t>(v) * width_;
    for (int u = 0; u < width_; ++u) {
      if (row[u] == 0) continue;
      Component& c = components_[static_cast<std::size_t>(find(row[u]))];
      c.u0 = std::min(c.u0, u);
      c.u1 = std::max(c.u1, u);
      c.v0 = std::min(c.v0, v);
      c.v1 = std::max(c.v1, v);
      ++c.area;
      c.peak = std::max(c.peak, luma(u, v));
    }
  }
  // The spots, in the raster order of their first pixel (roots are the smallest labels).
  BeaconResult result;
  const std::size_t capacity = std::min(out.size(), config_.max_spots);
  for (int l = 1; l < next; ++l) {
    if (parent_[static_cast<std::size_t>(l)] != l) continue;
    const Component& c = components_[static_cast<std::size_t>(l)];
    if (c.area < config_.min_area_px || c.area > config_.max_area_px || result.count >= capacity) {
      ++result.dropped;
      continue;
    }
    const int u0 = std::max(0, c.u0 - config_.halo_px), u1 = std::min(width_ - 1, c.u1 + config_.halo_px);
    const int v0 = std::max(0, c.v0 - config_.halo_px), v1 = std::min(height_ - 1, c.v1 + config_.halo_px);
    double border = 0.0;
    int border_n = 0;
    for (int v = v0; v <= v1; ++v)
      for (int u = u0; u <= u1; ++u)
        if (v == v0 || v == v1 || u == u0 || u == u1) {
          border += luma(u, v);
          ++border_n;
        }
    const double background = border / border_n;
    double sw = 0.0, su = 0.0, sv = 0.0;
    for (int v = v0; v <= v1; ++v)
      for (int u = u0; u <= u1; ++u) {
        const double w = luma(u, v) - background;
        if (w <= 0.0) continue;
        sw += w;
        su += w * u;
        sv += w * v;
      }
    BeaconSpot& s = out[result.count++];
    s.area_px = c.area;
    s.peak = c.peak;
    s.weight = sw;
    // Nothing above the background only when the spot's box is clipped by the frame's edge
    // so that its border is the spot itself; then the box's centre.
    s.u = sw > 0.0 ? su / sw : (c.u0 + c.u1) / 2.0;
    s.v = sw > 0.0 ? sv / sw : (c.v0 + c.v1) / 2.0;
  }
  return result;
}

}  // namespace touchline::vision
