#pragma once
// Test frames with QR landmarks: a wall, codes on it, rendered by the simulated world's
// renderer through a known camera, turned into YUYV with seeded sensor noise (2 levels, as
// the simulated camera's default), and the ground truth of each code's corners.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "touchline/field/field.hpp"
#include "touchline/hal/camera.hpp"
#include "touchline/hal/camera_model.hpp"
#include "touchline/mocks/scene_renderer.hpp"

namespace touchline::test {

struct YuyvFrame {
  int width = 0, height = 0;
  std::vector<std::byte> bytes;
  hal::FrameView view() const {
    hal::FrameView v;
    v.data = bytes;
    v.width = static_cast<std::uint32_t>(width);
    v.height = static_cast<std::uint32_t>(height);
    v.stride_bytes = static_cast<std::uint32_t>(width * 2);
    v.pixel_format = hal::PixelFormat::yuyv;
    return v;
  }
};

// BT.601 studio range, as the simulated camera encodes; noise on each pixel's luma.
inline YuyvFrame to_yuyv(const std::vector<std::uint8_t>& rgb, int width, int height, double noise_std,
                         std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_std);
  YuyvFrame f{width, height, std::vector<std::byte>(static_cast<std::size_t>(width) * height * 2)};
  auto clamp8 = [](double x) { return static_cast<std::uint8_t>(std::lround(std::clamp(x, 0.0, 255.0))); };
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; u += 2) {
      const std::uint8_t* p = &rgb[(static_cast<std::size_t>(v) * width + u) * 3];
      double y[2], cb = 0, cr = 0;
      for (int k = 0; k < 2; ++k) {
        const double r = p[3 * k], g = p[3 * k + 1], b = p[3 * k + 2];
        y[k] = 16 + 0.257 * r + 0.504 * g + 0.098 * b + (noise_std > 0 ? noise(rng) : 0.0);
        cb += (128 - 0.148 * r - 0.291 * g + 0.439 * b) / 2;
        cr += (128 + 0.439 * r - 0.368 * g - 0.071 * b) / 2;
      }
      std::byte* out = &f.bytes[(static_cast<std::size_t>(v) * width + u) * 2];
      out[0] = std::byte{clamp8(y[0])};
      out[1] = std::byte{clamp8(cb)};
      out[2] = std::byte{clamp8(y[1])};
      out[3] = std::byte{clamp8(cr)};
    }
  }
  return f;
}

// The printed corners of a coded landmark (top-left, top-right, bottom-right, bottom-left,
// as a viewer in front of it sees them), in the field frame; the renderer's construction.
inline std::array<hal::Vec3, 4> code_corners(const field::CodedLandmark& c) {
  const hal::Vec3 n{std::cos(c.facing_rad), std::sin(c.facing_rad), 0.0};
  const hal::Vec3 right{-n[1], n[0], 0.0};
  const double h = c.size_m / 2.0;
  const hal::Vec3 o{c.center[0], c.center[1], c.center[2]};
  auto at = [&](double a, double b) { return hal::Vec3{o[0] + a * right[0], o[1] + a * right[1], o[2] + b}; };
  return {at(-h, h), at(h, h), at(h, -h), at(-h, -h)};
}

// Where those corners appear in the image. The renderer's pixel (0, 0) covers
// [-0.5, 0.5]: a decoder's corner at a module boundary in integer pixel coordinates is
// half a pixel further on; the comparison allows for it in its tolerance.
inline std::array<hal::Pixel, 4> projected_corners(const field::CodedLandmark& c, const mocks::CameraPose& pose,
                                                   const hal::CameraIntrinsics& k) {
  std::array<hal::Pixel, 4> out{};
  const auto corners = code_corners(c);
  for (std::size_t i = 0; i < 4; ++i) out[i] = hal::project(k, mocks::to_camera_frame(pose, corners[i])).value();
  return out;
}

}  // namespace touchline::test
