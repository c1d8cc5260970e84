#pragma once
// The simulated camera: renders the world as the camera sees it from the head's pose at
// each frame's capture time (frames on a grid of the camera's rate from the world's
// start), then adds what a webcam adds: Gaussian sensor noise, a horizontal blur while the
// head pans during the exposure, and, when switched on, a slow auto-exposure drift (the
// Ball Blaster report's main pain). Frames come out in the configured format (YUYV, GREY
// or RGB24) in a ring of buffers, with sequence numbers and capture timestamps; a frame
// the caller never asked for is counted as dropped.

#include <cstdint>
#include <optional>
#include <vector>

#include "touchline/hal/camera.hpp"
#include "touchline/hal/camera_model.hpp"
#include "touchline/hal/clock.hpp"
#include "touchline/mocks/fault_window.hpp"
#include "touchline/mocks/scene_renderer.hpp"
#include "touchline/mocks/sim_world.hpp"

namespace touchline::mocks {

struct SimCameraConfig {
  hal::CameraFormat format{320, 240, hal::PixelFormat::yuyv, 15.0};
  hal::CameraIntrinsics intrinsics;  // width and height must match the format
  // When set, an omnidirectional camera looking down through its mirror (fixed to the body;
  // `intrinsics` and the head are then unused).
  std::optional<hal::OmniIntrinsics> omni;
  CameraMount mount;
  bool on_head = true;              // false: fixed to the body, looking ahead at fixed_tilt_rad
  double fixed_tilt_rad = 0.0;
  double noise_std = 2.0;           // sensor noise, in 8-bit levels
  double exposure_s = 0.02;         // for the motion blur
  CameraOptics optics;              // the exposure's brightness and the lens's blur of lights
  bool pixel_jitter = false;        // each pixel sampled at a seeded point within it (SceneRenderer::set_pixel_jitter)
  bool motion_blur = true;
  double exposure_drift = 0.0;      // amplitude of the auto-exposure drift (0.2: +-20 % brightness)
  double drift_period_s = 8.0;
  std::size_t buffers = 4;
  // Faults, as the real camera shows them through the HAL:
  double drop_rate = 0.0;     // frames lost on the way (a gap in the sequence numbers)
  FaultWindow stall{};        // no frames come: acquire() times out
  FaultWindow disconnect{};   // the device is gone (ENODEV): disconnected errors, then it is back
};

class SimCamera final : public hal::Camera {
 public:
  SimCamera(std::string name, SimWorld& world, const hal::Clock& clock, field::Field field, SimCameraConfig config);

  hal::CameraFormat format() const override { return config_.format; }
  hal::Result<hal::FrameView> acquire(hal::Duration timeout) override;
  void release(const hal::FrameView& frame) override;
  std::uint64_t dropped_frames() const override { return dropped_; }

  // Renders the frame a camera at this robot pose and head angles would capture, into
  // `rgb` (width * height * 3), without noise: for `touchline render` and tests.
  void render_clean(const hal::Pose2& robot, double pan_rad, double tilt_rad, std::vector<std::uint8_t>& rgb) const;
  const SceneRenderer& renderer() const { return renderer_; }
  // How far the view swept across the image during the exposure of the frame captured at
  // `capture` (the head's pan and the body's turn), in pixels: the length of its blur.
  double motion_blur_px(hal::Timestamp capture) const;

 private:
  hal::Result<hal::ConfigureReport> on_configure() override;
  hal::Result<void> on_start() override;
  hal::Result<void> on_stop() override { return hal::ok(); }
  void produce(std::int64_t index, std::size_t buffer);
  CameraPose pose_of(const hal::Pose2& robot, double pan_rad, double tilt_rad) const;
  bool lost(std::int64_t index) const;  // the fault: this frame never arrives
  void effects(std::int64_t index, double blur_px, double gain);
  void encode(std::vector<std::byte>& out) const;

  SimWorld& world_;
  const hal::Clock& clock_;
  SimCameraConfig config_;
  SceneRenderer renderer_;
  std::vector<std::uint8_t> rgb_;                // the rendered frame
  std::vector<std::uint8_t> blurred_;
  std::vector<std::vector<std::byte>> buffers_;  // what the caller gets views into
  std::vector<bool> held_;
  std::vector<std::int16_t> noise_table_;
  std::uint64_t noise_seed_ = 0;
  std::int64_t last_index_ = -1;
  std::uint64_t dropped_ = 0;
  std::uint32_t stride_ = 0;
};

}  // namespace touchline::mocks
