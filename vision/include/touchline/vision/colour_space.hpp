#pragma once
// The colour conversions the colour tables need: YUV as webcams deliver it (BT.601,
// studio range: Y 16..235, U and V 16..240 around 128, in the same integer arithmetic as
// the simulated camera's encoder) to and from 8-bit RGB, and HSI (the AVBSLS paper's
// colour space, of which it uses H and S only).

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

Yuv rgb_to_yuv(Rgb8 c);
Rgb8 yuv_to_rgb(Yuv c);
Hsi rgb_to_hsi(Rgb8 c);

// `rgb` (width * height * 3) as a YUYV frame (width even) into `yuyv` (width * height * 2
// bytes, no padding): each pair of pixels shares the chroma of its mean colour, exactly
// as the simulated camera encodes its frames.
void encode_yuyv(std::span<const std::uint8_t> rgb, int width, int height, std::span<std::uint8_t> yuyv);

}  // namespace touchline::vision
