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
      int same = 0;
      if (above && below && u > 0 && u + 1 < w) {  // inside the image: the nine, unrolled
        same = (above[u - 1] == c) + (above[u] == c) + (above[u + 1] == c) + (row[u - 1] == c) + 1 +
               (row[u + 1] == c) + (below[u - 1] == c) + (below[u] == c) + (below[u + 1] == c);
      } else {
        const int a = u > 0 ? u - 1 : 0, b = u + 1 < w ? u + 1 : w - 1;
        for (int x = a; x <= b; ++x) {
          same += row[x] == c;
          if (above) same += above[x] == c;
          if (below) same += below[x] == c;
        }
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
  check(img);
  return apply_columns(img, 0, img.width(), 0, img.height());
}

// On a sampled image: every goal pixel lies in a block sampled whole, and a column without
// goal pixels has nothing for either rule to do (rule 2 clears grass above a goal, rule 3
// removes goal pixels), so only the columns from the first to the last with a goal pixel.
// And a run of two or more pixels down a column (a goal's top, the grass line) lies in
// blocks sampled whole too: outside them only the grid is classified, one pixel in `step`
// rows. So the searches need only the rows from the first to the last whole block.
FloorRules::Removed FloorRules::apply(ClassImage& img, const SampledBlocks& where) {
  check(img);
  int first = img.width(), last = -1;
  int top = img.height(), bottom = 0;  // the rows of the blocks sampled whole
  for (const std::int32_t b : where.blocks) {
    int u0, v0, u1, v1;
    where.bounds(b, u0, v0, u1, v1);
    top = std::min(top, v0);
    bottom = std::max(bottom, v1);
    if (u0 >= first && u1 - 1 <= last) continue;  // inside the span already
    for (int v = v0; v < v1; ++v) {
      const ColourClass* row = img.row(v);
      for (int u = u0; u < u1; ++u) {
        if (!goals_[row[u]]) continue;
        first = std::min(first, u);
        last = std::max(last, u);
      }
    }
  }
  if (last < first) return {};
  if (run_ < 2 && where.step > 1) {  // a run of one grid pixel counts: every row matters
    top = 0;
    bottom = img.height();
  }
  return apply_columns(img, first, last + 1, top, bottom);
}

void FloorRules::check(const ClassImage& img) const {
  if (static_cast<std::size_t>(img.width()) != top_goal_.size()) {
    throw std::invalid_argument("FloorRules: set up for " + std::to_string(top_goal_.size()) + " columns, given " +
                                std::to_string(img.width()));
  }
}

// The rules on columns [u0, u1), row by row (the image is stored by rows), the runs searched
// for in rows [v0, v1) only.
FloorRules::Removed FloorRules::apply_columns(ClassImage& img, int u0, int u1, int v0, int v1) {
  const int h = img.height();
  Removed removed;
  const auto col = [](int u) { return static_cast<std::size_t>(u); };
  // Rule 2: no grass above a goal. Find each column's topmost run of goal pixels (a lone
  // goal-coloured speck on the carpet must not clear the grass above it; rule 3 removes
  // it)...
  std::fill(top_goal_.begin() + u0, top_goal_.begin() + u1, -1);
  std::fill(grass_line_.begin() + u0, grass_line_.begin() + u1, 0);  // here: each column's goal streak
  int open = u1 - u0, lowest_top = -1;
  for (int v = v0; v < v1 && open > 0; ++v) {
    const ColourClass* row = img.row(v);
    for (int u = u0; u < u1; ++u) {
      if (top_goal_[col(u)] >= 0) continue;
      grass_line_[col(u)] = goals_[row[u]] ? grass_line_[col(u)] + 1 : 0;
      if (grass_line_[col(u)] == run_) {
        top_goal_[col(u)] = v - run_ + 1;
        lowest_top = std::max(lowest_top, top_goal_[col(u)]);
        --open;
      }
    }
  }
  // ... and clear the grass above it.
  for (int v = 0; v < lowest_top; ++v) {
    ColourClass* row = img.row(v);
    for (int u = u0; u < u1; ++u) {
      if (v < top_goal_[col(u)] && row[u] == grass_) {
        row[u] = kUnknown;
        ++removed.grass;
      }
    }
  }
  // Rule 3: no goal below the grass line (the first run of grass from the top; h when none).
  std::fill(grass_line_.begin() + u0, grass_line_.begin() + u1, h);
  std::fill(top_goal_.begin() + u0, top_goal_.begin() + u1, 0);  // here: each column's grass streak
  open = u1 - u0;
  int highest_line = h;
  for (int v = v0; v < v1 && open > 0; ++v) {
    const ColourClass* row = img.row(v);
    for (int u = u0; u < u1; ++u) {
      if (grass_line_[col(u)] < h) continue;
      top_goal_[col(u)] = row[u] == grass_ ? top_goal_[col(u)] + 1 : 0;
      if (top_goal_[col(u)] == run_) {
        grass_line_[col(u)] = v - run_ + 1;
        highest_line = std::min(highest_line, grass_line_[col(u)]);
        --open;
      }
    }
  }
  for (int v = std::max(v0, highest_line + 1); v < v1; ++v) {
    ColourClass* row = img.row(v);
    for (int u = u0; u < u1; ++u) {
      if (v > grass_line_[col(u)] && goals_[row[u]]) {
        row[u] = kUnknown;
        ++removed.goal;
      }
    }
  }
  return removed;
}

}  // namespace touchline::vision
