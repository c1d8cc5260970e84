#include "touchline/vision/colour_space.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace touchline::vision {

namespace {
std::uint8_t clamp8(int v) { return static_cast<std::uint8_t>(std::clamp(v, 0, 255)); }
}  // namespace

Hsi rgb_to_hsi(Rgb8 c) {
  const double r = c.r, g = c.g, b = c.b;
  const double sum = r + g + b;
  Hsi out;
  out.i = sum / (3.0 * 255.0);
  if (sum <= 0.0) return out;
  out.s = 1.0 - 3.0 * std::min({r, g, b}) / sum;
  const double num = 0.5 * ((r - g) + (r - b));
  const double den = std::sqrt((r - g) * (r - g) + (r - b) * (g - b));
  if (den <= 1e-9) return out;  // a grey: no hue
  double h = std::acos(std::clamp(num / den, -1.0, 1.0)) * 180.0 / std::numbers::pi;
  if (b > g) h = 360.0 - h;
  out.h_deg = h;
  return out;
}

void encode_yuyv(std::span<const std::uint8_t> rgb, int width, int height, std::span<std::uint8_t> yuyv) {
  const std::size_t pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  const std::uint8_t* p = rgb.data();
  for (std::size_t i = 0; i + 1 < pixels; i += 2) {
    const int r0 = p[3 * i], g0 = p[3 * i + 1], b0 = p[3 * i + 2];
    const int r1 = p[3 * i + 3], g1 = p[3 * i + 4], b1 = p[3 * i + 5];
    const int r = r0 + r1, g = g0 + g1, b = b0 + b1;  // twice the pair's mean
    yuyv[2 * i] = clamp8(16 + ((66 * r0 + 129 * g0 + 25 * b0 + 128) >> 8));
    yuyv[2 * i + 1] = clamp8(128 + ((-38 * r - 74 * g + 112 * b + 256) >> 9));
    yuyv[2 * i + 2] = clamp8(16 + ((66 * r1 + 129 * g1 + 25 * b1 + 128) >> 8));
    yuyv[2 * i + 3] = clamp8(128 + ((112 * r - 94 * g - 18 * b + 256) >> 9));
  }
}

}  // namespace touchline::vision
