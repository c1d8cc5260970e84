#pragma once
// A camera hands out frame views that point into the backend's own buffers (the mmap'd
// V4L2 buffers, or the simulator's render target) until they are released: no copy.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "touchline/hal/device.hpp"
#include "touchline/hal/time.hpp"

namespace touchline::hal {

enum class PixelFormat : unsigned char { yuyv, mjpeg, grey, rgb24 };
std::string_view to_string(PixelFormat format);
// Bytes per pixel of an uncompressed format; 0 for MJPEG, whose frames vary in size.
std::size_t bytes_per_pixel(PixelFormat format);

struct CameraFormat {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  PixelFormat pixel_format = PixelFormat::yuyv;
  double frames_per_second = 0.0;

  friend bool operator==(const CameraFormat&, const CameraFormat&) = default;
};

struct FrameView {
  std::span<const std::byte> data;  // valid until Camera::release(*this)
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::uint32_t stride_bytes = 0;   // bytes from one row to the next (>= width * bpp)
  PixelFormat pixel_format = PixelFormat::yuyv;
  std::uint64_t sequence = 0;       // the driver's frame counter: a gap is a dropped frame
  Timestamp capture_time;           // when the exposure ended, CLOCK_MONOTONIC
  std::uint32_t buffer_index = 0;   // which backend buffer this view points into

  // The bytes of row `y`; precondition y < height, uncompressed format.
  std::span<const std::byte> row(std::uint32_t y) const {
    return data.subspan(static_cast<std::size_t>(y) * stride_bytes,
                        static_cast<std::size_t>(width) * bytes_per_pixel(pixel_format));
  }
};

// Frames skipped between two views: sequence numbers should follow each other.
inline std::uint64_t frames_dropped_between(const FrameView& previous, const FrameView& next) {
  return next.sequence > previous.sequence + 1 ? next.sequence - previous.sequence - 1 : 0;
}

class Camera : public Device {
 public:
  using Device::Device;
  DeviceKind kind() const final { return DeviceKind::camera; }

  // The format in force after configure() (which may have adjusted the request).
  virtual CameraFormat format() const = 0;
  // The next frame, waiting at most `timeout`; ErrorCode::timeout when none came.
  virtual Result<FrameView> acquire(Duration timeout) = 0;
  // Gives the view's buffer back to the backend; the view must not be used after.
  virtual void release(const FrameView& frame) = 0;
  virtual std::uint64_t dropped_frames() const = 0;
};

}  // namespace touchline::hal
