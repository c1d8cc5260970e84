// Stable names of the HAL's enumerations, as they appear in board files, logs and JSON.

#include "touchline/hal/camera.hpp"
#include "touchline/hal/device.hpp"
#include "touchline/hal/health.hpp"

namespace touchline::hal {

std::string_view to_string(HealthState state) {
  switch (state) {
    case HealthState::ok: return "ok";
    case HealthState::degraded: return "degraded";
    case HealthState::failed: return "failed";
  }
  return "unknown";
}

std::string_view to_string(LifecycleState state) {
  switch (state) {
    case LifecycleState::unconfigured: return "unconfigured";
    case LifecycleState::configured: return "configured";
    case LifecycleState::active: return "active";
  }
  return "unknown";
}

std::string_view to_string(DeviceKind kind) {
  switch (kind) {
    case DeviceKind::camera: return "camera";
    case DeviceKind::pan_tilt: return "pan_tilt";
    case DeviceKind::digital_inputs: return "digital_inputs";
    case DeviceKind::digital_output: return "digital_output";
    case DeviceKind::wheel_drive: return "wheel_drive";
    case DeviceKind::compass: return "compass";
    case DeviceKind::range_sensor: return "range_sensor";
  }
  return "unknown";
}

std::string_view to_string(PixelFormat format) {
  switch (format) {
    case PixelFormat::yuyv: return "yuyv";
    case PixelFormat::mjpeg: return "mjpeg";
    case PixelFormat::grey: return "grey";
    case PixelFormat::rgb24: return "rgb24";
  }
  return "unknown";
}

std::size_t bytes_per_pixel(PixelFormat format) {
  switch (format) {
    case PixelFormat::yuyv: return 2;
    case PixelFormat::grey: return 1;
    case PixelFormat::rgb24: return 3;
    case PixelFormat::mjpeg: return 0;
  }
  return 0;
}

}  // namespace touchline::hal
