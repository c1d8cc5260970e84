#pragma once
// Reading a YUYV (YUV 4:2:2) frame where it lies, without converting it: two pixels share
// four bytes, Y0 U Y1 V, so pixel u has luma byte 2u and the chroma of its pair.

#include <cstddef>
#include <cstdint>

#include "touchline/hal/camera.hpp"

namespace touchline::vision {

struct Yuv {
  std::uint8_t y = 0, u = 0, v = 0;
};

class YuyvView {
 public:
  // Precondition: frame.pixel_format == yuyv.
  explicit YuyvView(const hal::FrameView& frame)
      : data_(reinterpret_cast<const std::uint8_t*>(frame.data.data())),
        width_(static_cast<int>(frame.width)),
        height_(static_cast<int>(frame.height)),
        stride_(frame.stride_bytes) {}
  YuyvView(const std::uint8_t* data, int width, int height, std::size_t stride)
      : data_(data), width_(width), height_(height), stride_(stride) {}

  int width() const { return width_; }
  int height() const { return height_; }
  Yuv at(int u, int v) const {
    const std::uint8_t* pair = data_ + static_cast<std::size_t>(v) * stride_ + static_cast<std::size_t>(u & ~1) * 2;
    return {pair[(u & 1) * 2], pair[1], pair[3]};
  }
  const std::uint8_t* row(int v) const { return data_ + static_cast<std::size_t>(v) * stride_; }

 private:
  const std::uint8_t* data_;
  int width_, height_;
  std::size_t stride_;
};

}  // namespace touchline::vision
