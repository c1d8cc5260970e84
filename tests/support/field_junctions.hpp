#pragma once
// The L junctions of a field's painted lines, for the corner tests' ground truth: where two
// lines share an end at a right angle (the field's own corners, the penalty and goal
// areas' corners).

#include <array>
#include <cmath>
#include <vector>

#include "touchline/field/field.hpp"

namespace touchline::testing {

inline std::vector<std::array<double, 2>> l_junctions(const field::Field& f) {
  std::vector<std::array<double, 2>> out;
  auto same = [](const auto& a, const auto& b) { return std::hypot(a[0] - b[0], a[1] - b[1]) < 1e-6; };
  for (std::size_t i = 0; i < f.lines.size(); ++i) {
    for (std::size_t j = i + 1; j < f.lines.size(); ++j) {
      const auto& a = f.lines[i];
      const auto& b = f.lines[j];
      for (const auto& pa : {a.from, a.to}) {
        for (const auto& pb : {b.from, b.to}) {
          if (!same(pa, pb)) continue;
          const double ax = a.to[0] - a.from[0], ay = a.to[1] - a.from[1];
          const double bx = b.to[0] - b.from[0], by = b.to[1] - b.from[1];
          if (std::abs(ax * bx + ay * by) < 1e-6 * std::hypot(ax, ay) * std::hypot(bx, by)) out.push_back({pa[0], pa[1]});
        }
      }
    }
  }
  return out;
}

}  // namespace touchline::testing
