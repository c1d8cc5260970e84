#include "touchline/field/field.hpp"

#include <cmath>
#include <utility>

namespace touchline::field {

namespace {
// sRGB of each named colour as a camera sees it under even light: saturated, not pure,
// so that thresholds tuned on them carry over to real pictures.
const std::vector<std::pair<std::string, Rgb>>& palette() {
  static const std::vector<std::pair<std::string, Rgb>> colors = {
      {"green", {30, 140, 50}},   {"white", {235, 235, 235}}, {"yellow", {235, 210, 30}},
      {"blue", {30, 80, 200}},    {"orange", {250, 120, 20}}, {"pink", {240, 100, 180}},
      {"black", {20, 20, 20}},    {"grey", {128, 128, 128}},  {"red", {210, 40, 40}},
      {"brown", {120, 80, 50}},   {"cyan", {40, 200, 220}},   {"beige", {215, 200, 170}},
  };
  return colors;
}
}  // namespace

std::optional<Rgb> named_color(std::string_view name) {
  for (const auto& [n, rgb] : palette())
    if (n == name) return rgb;
  return std::nullopt;
}

const std::vector<std::string>& color_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const auto& [n, rgb] : palette()) out.push_back(n);
    return out;
  }();
  return names;
}

GoalMouth goal_mouth(const Goal& g) {
  // Looking into the goal is looking along -facing; the viewer's left is that direction
  // turned a quarter counter-clockwise: (sin facing, -cos facing).
  const double lx = std::sin(g.facing_rad), ly = -std::cos(g.facing_rad);
  const double hw = g.width_m / 2.0;
  return {{g.center[0] + lx * hw, g.center[1] + ly * hw}, {g.center[0] - lx * hw, g.center[1] - ly * hw}};
}

std::optional<std::array<int, 2>> grid_block(const Field& f, double x_m, double y_m) {
  if (!f.grid) return std::nullopt;
  const auto& g = *f.grid;
  const double width = g.block_m * g.columns;
  const double height = g.block_m * g.rows;
  const double u = x_m + width / 2.0;
  const double v = y_m + height / 2.0;
  if (u < 0.0 || v < 0.0 || u >= width || v >= height) return std::nullopt;
  return std::array<int, 2>{static_cast<int>(std::floor(u / g.block_m)), static_cast<int>(std::floor(v / g.block_m))};
}

}  // namespace touchline::field
