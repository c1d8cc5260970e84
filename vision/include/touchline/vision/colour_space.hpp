#pragma once
// The colour conversions the colour tables need: YUV as webcams deliver it (BT.601,
// studio range: Y 16..235, U and V 16..240 around 128, in the same integer arithmetic as
// the simulated camera's encoder) to and from 8-bit RGB, and HSI (the AVBSLS paper's
// colour space, of which it uses H and S only).
// The coefficients are BT.601's, times 256, as in mocks/src/sim_camera.cpp's encoder.

#include <cstddef>
#include <cstdint>
#include <span>

#include "touchline/vision/yuyv.hpp"

namespace touchline::vision {

struct Rgb8 {
  std::uint8_t r = 0, g = 0, b = 0;
};

struct Hsi {
  double h_deg = 0.0;  // hue, 0..360 (0 for a grey, whose hue is undefined)
  double s = 0.0;      // saturation, 0..1: 1 - min(r, g, b) / I
  double i = 0.0;      // intensity, 0..1: (r + g + b) / 3 / 255
};

namespace detail {
constexpr std::uint8_t clamp8(int v) { return static_cast<std::uint8_t>(v < 0 ? 0 : v > 255 ? 255 : v); }
}  // namespace detail

// Inline: a compensated table's rebuild converts a quarter of a million colours.
constexpr Yuv rgb_to_yuv(Rgb8 c) {
  const int r = c.r, g = c.g, b = c.b;
  return {detail::clamp8(16 + ((66 * r + 129 * g + 25 * b + 128) >> 8)),
          detail::clamp8(128 + ((-38 * r - 74 * g + 112 * b + 128) >> 8)),
          detail::clamp8(128 + ((112 * r - 94 * g - 18 * b + 128) >> 8))};
}

constexpr Rgb8 yuv_to_rgb(Yuv c) {
  const int y = 298 * (c.y - 16), d = c.u - 128, e = c.v - 128;
  return {detail::clamp8((y + 409 * e + 128) >> 8), detail::clamp8((y - 100 * d - 208 * e + 128) >> 8),
          detail::clamp8((y + 516 * d + 128) >> 8)};
}
Hsi rgb_to_hsi(Rgb8 c);

// `rgb` (width * height * 3) as a YUYV frame (width even) into `yuyv` (width * height * 2
// bytes, no padding): each pair of pixels shares the chroma of its mean colour, exactly
// as the simulated camera encodes its frames.
void encode_yuyv(std::span<const std::uint8_t> rgb, int width, int height, std::span<std::uint8_t> yuyv);

}  // namespace touchline::vision
