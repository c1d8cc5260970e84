#pragma once
// A V4L2 camera (a USB webcam through uvcvideo; vivid in the kernel bench).
//
// configure() opens the device (a path, a /dev/v4l/by-id name, or "usb:VVVV:PPPP[:SERIAL]",
// the first capture node of that USB device, resolved by usb_discovery.hpp), checks it can capture and stream,
// negotiates the format and the frame rate, and reports what the driver changed, as
// libcamera's validate does: `valid`, `adjusted` with the changes, or an Error for a
// device that cannot do the request at all. It then sets the board's controls (exposure,
// gain, white balance, brightness; automatic exposure and white balance off, the lesson of
// the Ball Blaster report): a control the device lacks is a warning naming it.
//
// Streaming uses memory-mapped buffers (4 by default). acquire() waits with poll() at most
// its timeout, dequeues, and hands out a view into the mapped buffer itself; release()
// queues it again. No copy, no allocation. The buffer's kernel timestamp is the capture
// time (checked to be CLOCK_MONOTONIC, and not later than the dequeue); gaps in its
// sequence numbers are dropped frames.
// MJPEG frames are decoded (libturbojpeg) into a buffer of the backend's, as RGB24.
//
// A device that disappears (ENODEV: unplugged) is `disconnected`; each acquire() after it
// tries, at most every reopen_interval, to open it again, and streams on when it is back.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "touchline/drivers/v4l2_syscalls.hpp"
#include "touchline/hal/camera.hpp"

namespace touchline::drivers {

class UsbHotplugMonitor;
class UsbWatch;

// A control to set at configure(), by touchline's name of it.
struct V4l2ControlSetting {
  std::string name;  // "exposure", "gain", "white_balance", "brightness", "auto_exposure", "auto_white_balance"
  std::int64_t value = 0;
};

struct V4l2CameraConfig {
  std::string device = "/dev/video0";
  hal::CameraFormat request{320, 240, hal::PixelFormat::yuyv, 15.0};
  std::uint32_t buffers = 4;
  std::vector<V4l2ControlSetting> controls;
  hal::Duration reopen_interval = std::chrono::milliseconds(500);
  // Resolves a "usb:VVVV:PPPP[:SERIAL]" device (tests give one on a fake tree); nullptr:
  // the process's own.
  UsbHotplugMonitor* usb_monitor = nullptr;
};

// One control the device has, as VIDIOC_QUERYCTRL describes it.
struct V4l2ControlInfo {
  std::uint32_t id = 0;
  std::string name;  // the driver's ("Exposure Time, Absolute")
  std::int64_t minimum = 0, maximum = 0, step = 0, default_value = 0;
  std::uint32_t type = 0;
};

// touchline's control names to V4L2 control IDs ("exposure" -> V4L2_CID_EXPOSURE_ABSOLUTE).
std::uint32_t v4l2_control_id(std::string_view name);
// The names v4l2_control_id knows, for help and error messages.
const std::vector<std::string>& v4l2_control_names();

class V4l2Camera final : public hal::Camera {
 public:
  // The buffer_index of a decoded MJPEG frame's view (the mapped buffer was requeued).
  static constexpr std::uint32_t kDecodedBuffer = 0xFFFFFFFFu;

  V4l2Camera(std::string name, V4l2CameraConfig config, V4l2Syscalls& sys = system_v4l2_syscalls());
  ~V4l2Camera() override;

  hal::CameraFormat format() const override { return format_; }
  hal::Result<hal::FrameView> acquire(hal::Duration timeout) override;
  void release(const hal::FrameView& frame) override;
  std::uint64_t dropped_frames() const override { return dropped_; }

  // Set-up notes: controls the device lacks or clamped, a timestamp that is not monotonic.
  const std::vector<std::string>& warnings() const { return warnings_; }
  // The device's controls, read at configure().
  const std::vector<V4l2ControlInfo>& controls() const { return controls_; }
  const std::string& device_path() const { return path_; }
  const std::string& card() const { return card_; }
  std::uint64_t reopens() const { return reopens_; }
  // Frames stamped with their dequeue time: the driver's stamp was not CLOCK_MONOTONIC, or
  // lay in the future.
  std::uint64_t restamped_frames() const { return restamped_; }

 private:
  hal::Result<hal::ConfigureReport> on_configure() override;
  hal::Result<void> on_start() override;
  hal::Result<void> on_stop() override;

  hal::Result<std::vector<std::string>> resolve_device();
  hal::Result<void> open_device(std::string& adjustments);
  hal::Result<void> map_buffers();
  void unmap_and_close();
  hal::Result<void> stream_on();
  hal::Result<void> try_reopen();
  hal::Error errno_error(const char* what, int err) const;
  void set_controls(std::string& adjustments);

  V4l2CameraConfig config_;
  V4l2Syscalls& sys_;
  std::string path_;
  std::shared_ptr<const UsbWatch> usb_watch_;  // for a usb: device
  bool usb_failed_ = false;                     // the last resolve found nothing ...
  std::uint64_t usb_failed_generation_ = 0;     // ... at this generation of the watch
  std::string card_;
  int fd_ = -1;
  hal::CameraFormat format_;
  std::uint32_t fourcc_ = 0;
  std::uint32_t stride_ = 0;
  std::vector<std::pair<void*, std::size_t>> maps_;
  std::vector<std::uint8_t> decoded_;  // MJPEG frames, decoded
  void* decoder_ = nullptr;            // tjhandle
  bool streaming_ = false;
  bool disconnected_ = false;
  hal::Timestamp next_reopen_;
  std::uint64_t reopens_ = 0;
  std::uint64_t restamped_ = 0;
  std::uint64_t dropped_ = 0;
  std::uint64_t last_sequence_ = 0;
  bool have_sequence_ = false;
  std::vector<std::string> warnings_;
  std::vector<V4l2ControlInfo> controls_;
};

}  // namespace touchline::drivers
