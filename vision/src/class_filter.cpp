#include "touchline/vision/class_filter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace touchline::vision {

std::size_t filter_same_class(const ClassImage& in, ClassImage& out, const ClassMask& classes, int min_same) {
  const int w = in.width(), h = in.height();
  if (out.width() != w || out.height() != h) throw std::invalid_argument("filter_same_class: images of different sizes");
  std::size_t removed = 0;
  for (int v = 0; v < h; ++v) {
    const ColourClass* above = v > 0 ? in.row(v - 1) : nullptr;
    const ColourClass* row = in.row(v);
    const ColourClass* below = v + 1 < h ? in.row(v + 1) : nullptr;
    ColourClass* o = out.row(v);
    std::copy(row, row + w, o);
    for (int u = 0; u < w; ++u) {
      const ColourClass c = row[u];
      if (!classes[c]) continue;
      const int u0 = std::max(0, u - 1), u1 = std::min(w - 1, u + 1);
      int same = 0;
      for (int x = u0; x <= u1; ++x) {
        same += row[x] == c;
        if (above) same += above[x] == c;
        if (below) same += below[x] == c;
      }
      if (same < min_same) {
        o[u] = kUnknown;
        ++removed;
      }
    }
  }
  return removed;
}

double horizon_row(const hal::CameraIntrinsics& k, double tilt_rad) {
  // A ray at angle b above the optical axis leaves the camera level when b = -tilt; its row
  // is cy - fy tan(b).
  return k.cy + k.fy * std::tan(tilt_rad);
}

std::size_t reject_above_horizon(ClassImage& img, ColourClass cls, double row) {
  const int last = std::min(img.height(), static_cast<int>(std::ceil(row)));
  std::size_t n = 0;
  for (int v = 0; v < last; ++v) {
    ColourClass* r = img.row(v);
    for (int u = 0; u < img.width(); ++u) {
      if (r[u] == cls) {
        r[u] = kUnknown;
        ++n;
      }
    }
  }
  return n;
}

}  // namespace touchline::vision
