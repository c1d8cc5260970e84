#include "touchline/vision/class_filter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace touchline::vision {

namespace {

// Eq 17 for the pixels of [u0, u1) x [v0, v1); `out` already holds a copy of `in`.
std::size_t filter_rect(const ClassImage& in, ClassImage& out, const ClassMask& classes, int min_same, int u0, int v0,
                        int u1, int v1) {
  const int w = in.width(), h = in.height();
  std::size_t removed = 0;
  for (int v = v0; v < v1; ++v) {
    const ColourClass* above = v > 0 ? in.row(v - 1) : nullptr;
    const ColourClass* row = in.row(v);
    const ColourClass* below = v + 1 < h ? in.row(v + 1) : nullptr;
    ColourClass* o = out.row(v);
    for (int u = u0; u < u1; ++u) {
      const ColourClass c = row[u];
      if (!classes[c]) continue;
      const int a = u > 0 ? u - 1 : 0, b = u + 1 < w ? u + 1 : w - 1;
      int same = 0;
      for (int x = a; x <= b; ++x) {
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

void copy_checked(const ClassImage& in, ClassImage& out) {
  if (out.width() != in.width() || out.height() != in.height()) {
    throw std::invalid_argument("filter_same_class: images of different sizes");
  }
  if (in.height() > 0) std::copy(in.row(0), in.row(0) + static_cast<std::size_t>(in.width()) * in.height(), out.row(0));
}

std::size_t reject_rect(ClassImage& img, ColourClass cls, int u0, int v0, int u1, int v1) {
  std::size_t n = 0;
  for (int v = v0; v < v1; ++v) {
    ColourClass* r = img.row(v);
    for (int u = u0; u < u1; ++u) {
      if (r[u] == cls) {
        r[u] = kUnknown;
        ++n;
      }
    }
  }
  return n;
}

int first_row_below(double horizon, int height) {
  return std::clamp(static_cast<int>(std::ceil(horizon)), 0, height);
}

}  // namespace

std::size_t filter_same_class(const ClassImage& in, ClassImage& out, const ClassMask& classes, int min_same) {
  copy_checked(in, out);
  return filter_rect(in, out, classes, min_same, 0, 0, in.width(), in.height());
}

std::size_t filter_same_class(const ClassImage& in, ClassImage& out, const ClassMask& classes, int min_same,
                              const SampledBlocks& where) {
  copy_checked(in, out);
  std::size_t removed = 0;
  for (const std::int32_t b : where.blocks) {
    int u0, v0, u1, v1;
    where.bounds(b, u0, v0, u1, v1);
    removed += filter_rect(in, out, classes, min_same, u0, v0, u1, v1);
  }
  return removed;
}

double horizon_row(const hal::CameraIntrinsics& k, double tilt_rad) {
  // A ray at angle b above the optical axis leaves the camera level when b = -tilt; its row
  // is cy - fy tan(b).
  return k.cy + k.fy * std::tan(tilt_rad);
}

std::size_t reject_above_horizon(ClassImage& img, ColourClass cls, double row) {
  return reject_rect(img, cls, 0, 0, img.width(), first_row_below(row, img.height()));
}

std::size_t reject_above_horizon(ClassImage& img, ColourClass cls, double row, const SampledBlocks& where) {
  const int last = first_row_below(row, img.height());
  std::size_t n = 0;
  for (const std::int32_t b : where.blocks) {
    int u0, v0, u1, v1;
    where.bounds(b, u0, v0, u1, v1);
    if (v0 < last) n += reject_rect(img, cls, u0, v0, u1, std::min(v1, last));
  }
  return n;
}

FloorRules::FloorRules(int width, ColourClass grass, ClassMask goals, int run)
    : grass_(grass), goals_(goals), run_(std::max(1, run)), top_goal_(static_cast<std::size_t>(width), -1),
      grass_line_(static_cast<std::size_t>(width), 0) {}

FloorRules::Removed FloorRules::apply(ClassImage& img) {
  if (static_cast<std::size_t>(img.width()) != top_goal_.size()) {
    throw std::invalid_argument("FloorRules: set up for " + std::to_string(top_goal_.size()) + " columns, given " +
                                std::to_string(img.width()));
  }
  const int w = img.width(), h = img.height();
  Removed removed;
  // Rule 2: no grass above a goal. Find each column's topmost run of goal pixels (a lone
  // goal-coloured speck on the carpet must not clear the grass above it; rule 3 removes
  // it)...
  std::fill(top_goal_.begin(), top_goal_.end(), -1);
  std::fill(grass_line_.begin(), grass_line_.end(), 0);  // here: each column's goal streak
  int columns_left = w;
  for (int v = 0; v < h && columns_left > 0; ++v) {
    const ColourClass* row = img.row(v);
    for (int u = 0; u < w; ++u) {
      const auto i = static_cast<std::size_t>(u);
      if (top_goal_[i] >= 0) continue;
      grass_line_[i] = goals_[row[u]] ? grass_line_[i] + 1 : 0;
      if (grass_line_[i] == run_) {
        top_goal_[i] = v - run_ + 1;
        --columns_left;
      }
    }
  }
  // ... and clear the grass above it.
  for (int u = 0; u < w; ++u) {
    const int top = top_goal_[static_cast<std::size_t>(u)];
    for (int v = 0; v < top; ++v) {
      ColourClass& c = img.row(v)[u];
      if (c == grass_) {
        c = kUnknown;
        ++removed.grass;
      }
    }
  }
  // Rule 3: no goal below the grass line.
  std::fill(grass_line_.begin(), grass_line_.end(), h);
  for (int u = 0; u < w; ++u) {
    int streak = 0;
    for (int v = 0; v < h; ++v) {
      streak = img.row(v)[u] == grass_ ? streak + 1 : 0;
      if (streak == run_) {
        grass_line_[static_cast<std::size_t>(u)] = v - run_ + 1;
        break;
      }
    }
    for (int v = grass_line_[static_cast<std::size_t>(u)] + 1; v < h; ++v) {
      ColourClass& c = img.row(v)[u];
      if (goals_[c]) {
        c = kUnknown;
        ++removed.goal;
      }
    }
  }
  return removed;
}

}  // namespace touchline::vision
