#include "touchline/vision/goal_corners.hpp"

#include <cmath>

namespace touchline::vision {

namespace {

struct Search {
  const ClassImage& img;
  const ColourTable& table;
  const YuyvView& frame;
  int run;

  ColourClass at(int u, int v) const {
    const ColourClass c = img.at(u, v);
    return c != kUnknown ? c : table.classify(frame.at(u, v));
  }
  // `run` pixels of `c` from (u, v) on in the step (du, dv), all inside the image.
  bool run_of(int u, int v, int du, int dv, ColourClass c) const {
    for (int i = 0; i < run; ++i, u += du, v += dv) {
      if (!img.contains(u, v) || at(u, v) != c) return false;
    }
    return true;
  }
};

// From the goal's middle along its row in direction `du` (-1 left, +1 right), then down.
GoalCorner corner(const Search& s, const GoalCornerConfig& k, int u0, int v0, int du, double horizon) {
  GoalCorner out;
  int last_goal = -1, wall_u = -1;
  for (int u = u0; s.img.contains(u, v0); u += du) {
    const ColourClass c = s.at(u, v0);
    if (c == k.goal) last_goal = u;
    if (c == k.wall && last_goal >= 0 && s.run_of(u, v0, du, 0, k.wall)) {
      wall_u = u;
      break;
    }
  }
  if (wall_u < 0) return out;
  if (std::abs(wall_u - last_goal) - 1 > k.max_gap_px) {
    out.occluded = true;
    return out;
  }
  int last_wall = -1, grass_v = -1;
  for (int v = v0; s.img.contains(wall_u, v); ++v) {
    const ColourClass c = s.at(wall_u, v);
    if (c == k.wall) last_wall = v;
    if (c == k.grass && last_wall >= 0 && s.run_of(wall_u, v, 0, 1, k.grass)) {
      grass_v = v;
      break;
    }
  }
  if (grass_v < 0) return out;
  if (grass_v - last_wall - 1 > k.max_gap_px) {
    out.occluded = true;
    return out;
  }
  out.u = (last_goal + wall_u) / 2.0;
  out.v = (last_wall + grass_v) / 2.0;
  out.found = out.v >= horizon;
  return out;
}

// From the goal pixels' count and sums: their mean, and the corners searched from it.
GoalCorners corners_from(const ClassImage& img, const ColourTable& table, const YuyvView& frame,
                         const GoalCornerConfig& config, double horizon_row, int n, double su, double sv) {
  GoalCorners out;
  out.goal_pixels = n;
  if (n < config.min_goal_pixels) return out;
  out.mid_u = su / n;
  out.mid_v = sv / n;
  const Search s{img, table, frame, config.run};
  const int u0 = static_cast<int>(std::lround(out.mid_u)), v0 = static_cast<int>(std::lround(out.mid_v));
  out.left = corner(s, config, u0, v0, -1, horizon_row);
  out.right = corner(s, config, u0, v0, +1, horizon_row);
  return out;
}

}  // namespace

GoalCorners find_goal_corners(const ClassImage& img, const ColourTable& table, const YuyvView& frame,
                              const GoalCornerConfig& config, double horizon_row) {
  double su = 0.0, sv = 0.0;
  int n = 0;
  for (int v = 0; v < img.height(); ++v) {
    const ColourClass* row = img.row(v);
    for (int u = 0; u < img.width(); ++u) {
      if (row[u] != config.goal) continue;
      su += u;
      sv += v;
      ++n;
    }
  }
  return corners_from(img, table, frame, config, horizon_row, n, su, sv);
}

GoalCorners find_goal_corners(const ClassImage& img, const ColourTable& table, const YuyvView& frame,
                              const GoalCornerConfig& config, double horizon_row, const SampledBlocks& where) {
  double su = 0.0, sv = 0.0;
  int n = 0;
  for (const std::int32_t b : where.blocks) {
    int u0, v0, u1, v1;
    where.bounds(b, u0, v0, u1, v1);
    for (int v = v0; v < v1; ++v) {
      const ColourClass* row = img.row(v);
      for (int u = u0; u < u1; ++u) {
        if (row[u] != config.goal) continue;
        su += u;
        sv += v;
        ++n;
      }
    }
  }
  return corners_from(img, table, frame, config, horizon_row, n, su, sv);
}

}  // namespace touchline::vision
