#include "touchline/drivers/v4l2_camera.hpp"

#include "touchline/drivers/usb_hotplug.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <turbojpeg.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sys/ioctl.h>

namespace touchline::drivers {

namespace {

class SystemSyscalls final : public V4l2Syscalls {
 public:
  int open(const char* path, int flags) override { return ::open(path, flags); }
  int close(int fd) override { return ::close(fd); }
  int ioctl(int fd, unsigned long request, void* arg) override {
    int r;
    do {
      r = ::ioctl(fd, request, arg);
    } while (r < 0 && errno == EINTR);
    return r;
  }
  void* mmap(std::size_t length, int fd, off_t offset) override {
    return ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, fd, offset);
  }
  int munmap(void* address, std::size_t length) override { return ::munmap(address, length); }
  int poll(pollfd* fds, nfds_t count, int timeout_ms) override { return ::poll(fds, count, timeout_ms); }
};

std::uint32_t fourcc_of(hal::PixelFormat f) {
  switch (f) {
    case hal::PixelFormat::yuyv: return V4L2_PIX_FMT_YUYV;
    case hal::PixelFormat::mjpeg: return V4L2_PIX_FMT_MJPEG;
    case hal::PixelFormat::grey: return V4L2_PIX_FMT_GREY;
    case hal::PixelFormat::rgb24: return V4L2_PIX_FMT_RGB24;
  }
  return V4L2_PIX_FMT_YUYV;
}

bool format_of(std::uint32_t fourcc, hal::PixelFormat& out) {
  switch (fourcc) {
    case V4L2_PIX_FMT_YUYV: out = hal::PixelFormat::yuyv; return true;
    case V4L2_PIX_FMT_MJPEG:
    case V4L2_PIX_FMT_JPEG: out = hal::PixelFormat::mjpeg; return true;
    case V4L2_PIX_FMT_GREY: out = hal::PixelFormat::grey; return true;
    case V4L2_PIX_FMT_RGB24: out = hal::PixelFormat::rgb24; return true;
    default: return false;
  }
}

std::string fourcc_text(std::uint32_t f) {
  std::string s(4, ' ');
  for (int i = 0; i < 4; ++i) s[static_cast<std::size_t>(i)] = static_cast<char>((f >> (8 * i)) & 0xFF);
  return s;
}

// "Exposure Time, Absolute" -> "exposure_time_absolute".
std::string normalised(std::string_view name) {
  std::string out;
  for (char c : name) {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    } else if (!out.empty() && out.back() != '_') {
      out += '_';
    }
  }
  while (!out.empty() && out.back() == '_') out.pop_back();
  return out;
}

struct NamedControl {
  const char* name;
  std::uint32_t id;
};
// touchline's names for the controls a soccer robot sets. The auto controls come first:
// set in this order, automatic exposure and white balance are off before the manual
// values are written (a driver ignores a manual exposure while auto is on).
constexpr NamedControl kControls[] = {
    {"auto_exposure", V4L2_CID_EXPOSURE_AUTO},         // menu: 1 manual, 3 aperture priority (auto)
    {"auto_white_balance", V4L2_CID_AUTO_WHITE_BALANCE},  // 0 off, 1 on
    {"exposure", V4L2_CID_EXPOSURE_ABSOLUTE},          // 100 us units on uvcvideo
    {"gain", V4L2_CID_GAIN},
    {"white_balance", V4L2_CID_WHITE_BALANCE_TEMPERATURE},  // kelvin
    {"brightness", V4L2_CID_BRIGHTNESS},
    {"contrast", V4L2_CID_CONTRAST},
    {"saturation", V4L2_CID_SATURATION},
};

int remaining_ms(hal::Timestamp now, hal::Timestamp deadline) {
  const auto left = deadline - now;
  if (left <= hal::Duration::zero()) return 0;
  return static_cast<int>((left.count() + 999'999) / 1'000'000);  // round up: never wake early
}

hal::Timestamp monotonic_now() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return hal::Timestamp::from_ns(static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec);
}

}  // namespace

V4l2Syscalls& system_v4l2_syscalls() {
  static SystemSyscalls sys;
  return sys;
}

std::uint32_t v4l2_control_id(std::string_view name) {
  for (const auto& c : kControls) {
    if (name == c.name) return c.id;
  }
  return 0;
}

const std::vector<std::string>& v4l2_control_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& c : kControls) n.emplace_back(c.name);
    return n;
  }();
  return names;
}

V4l2Camera::V4l2Camera(std::string name, V4l2CameraConfig config, V4l2Syscalls& sys)
    : Camera(std::move(name)), config_(std::move(config)), sys_(sys) {}

V4l2Camera::~V4l2Camera() {
  unmap_and_close();
  if (decoder_ != nullptr) tjDestroy(static_cast<tjhandle>(decoder_));
}

hal::Error V4l2Camera::errno_error(const char* what, int err) const {
  const auto code = (err == ENODEV || err == ENOENT || err == ENXIO) ? hal::ErrorCode::disconnected
                    : err == ETIMEDOUT                                ? hal::ErrorCode::timeout
                                                                      : hal::ErrorCode::io;
  return hal::Error::format(code, name(), "%s %s: %s", what, path_.c_str(), strerrordesc_np(err));
}

// "usb:VVVV:PPPP[:SERIAL]": the video nodes of that USB device (usb_discovery.hpp), in
// order; anything else is a path (a /dev/v4l/by-id link resolves like any other).
hal::Result<std::vector<std::string>> V4l2Camera::resolve_device() {
  const std::string& d = config_.device;
  if (!is_usb_name(d)) return std::vector<std::string>{d};
  auto usb = parse_usb_name(d);
  if (!usb) return usb.error();
  auto& monitor = config_.usb_monitor != nullptr ? *config_.usb_monitor : UsbHotplugMonitor::system();
  if (!usb_watch_) usb_watch_ = monitor.watch(*usb);
  // While the hot-plug monitor has seen no change since the last failed look and the
  // camera is not there, do not look again (the reopen path runs in the control loop).
  const std::uint64_t generation = usb_watch_->generation();
  if (usb_failed_ && generation == usb_failed_generation_ && !usb_watch_->present()) {
    return hal::Error::format(hal::ErrorCode::disconnected, name(), "%s not plugged in; waiting for the hot-plug monitor",
                              d.c_str());
  }
  auto nodes = monitor.resolve(*usb, UsbNodeKind::video);
  usb_failed_ = !nodes.ok();
  usb_failed_generation_ = generation;
  if (!nodes) return hal::Error(nodes.error().code(), name(), nodes.error().message());
  return nodes;
}

hal::Result<void> V4l2Camera::open_device(std::string& adjustments) {
  auto candidates = resolve_device();
  if (!candidates) return candidates.error();
  // A webcam has a capture node and a metadata node: take the first that can capture.
  for (std::size_t i = 0; i < candidates->size(); ++i) {
    const bool last = i + 1 == candidates->size();
    path_ = (*candidates)[i];
    fd_ = sys_.open(path_.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) {
      const int err = errno;
      if (!last) continue;
      if (err == EACCES) {
        return hal::Error::format(hal::ErrorCode::io, name(),
                                  "open %s: permission denied (is the user in group 'video'?)", path_.c_str());
      }
      return errno_error("open", err);
    }
    v4l2_capability cap{};
    if (sys_.ioctl(fd_, VIDIOC_QUERYCAP, &cap) < 0) {
      const int err = errno;
      if (!last) {
        (void)sys_.close(fd_);
        fd_ = -1;
        continue;
      }
      return errno_error(err == ENOTTY ? "not a V4L2 device:" : "VIDIOC_QUERYCAP", err);
    }
    card_ = reinterpret_cast<const char*>(cap.card);
    const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) != 0 ? cap.device_caps : cap.capabilities;
    if ((caps & V4L2_CAP_VIDEO_CAPTURE) == 0 || (caps & V4L2_CAP_STREAMING) == 0) {
      if (!last) {
        (void)sys_.close(fd_);
        fd_ = -1;
        continue;
      }
      return hal::Error::format(hal::ErrorCode::not_supported, name(),
                                "%s (%s) cannot capture video by streaming (a metadata or output node?)",
                                path_.c_str(), card_.c_str());
    }
    break;
  }

  // Formats: the one asked for if offered, else the first of ours the device has.
  std::vector<std::uint32_t> offered;
  for (std::uint32_t i = 0;; ++i) {
    v4l2_fmtdesc d{};
    d.index = i;
    d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (sys_.ioctl(fd_, VIDIOC_ENUM_FMT, &d) < 0) break;
    offered.push_back(d.pixelformat);
  }
  std::uint32_t want = fourcc_of(config_.request.pixel_format);
  if (std::find(offered.begin(), offered.end(), want) == offered.end()) {
    std::uint32_t fallback = 0;
    for (auto f : {V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_RGB24}) {
      if (fallback == 0 && std::find(offered.begin(), offered.end(), f) != offered.end()) fallback = f;
    }
    if (fallback == 0) {
      std::string list;
      for (auto f : offered) list += (list.empty() ? "" : ", ") + fourcc_text(f);
      return hal::Error::format(hal::ErrorCode::not_supported, name(),
                                "%s offers none of YUYV, MJPG, GREY, RGB3 (it has: %s)", path_.c_str(), list.c_str());
    }
    adjustments += "format " + fourcc_text(want) + " -> " + fourcc_text(fallback) + " (not offered); ";
    want = fallback;
  }

  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fmt.fmt.pix.width = config_.request.width;
  fmt.fmt.pix.height = config_.request.height;
  fmt.fmt.pix.pixelformat = want;
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  if (sys_.ioctl(fd_, VIDIOC_S_FMT, &fmt) < 0) return errno_error("VIDIOC_S_FMT", errno);
  if (fmt.fmt.pix.pixelformat != want) {
    adjustments += "format " + fourcc_text(want) + " -> " + fourcc_text(fmt.fmt.pix.pixelformat) + "; ";
  }
  hal::PixelFormat got{};
  if (!format_of(fmt.fmt.pix.pixelformat, got)) {
    return hal::Error::format(hal::ErrorCode::not_supported, name(), "the driver chose format %s, which touchline cannot use",
                              fourcc_text(fmt.fmt.pix.pixelformat).c_str());
  }
  if (fmt.fmt.pix.width != config_.request.width || fmt.fmt.pix.height != config_.request.height) {
    char note[96];
    std::snprintf(note, sizeof note, "size %ux%u -> %ux%u; ", config_.request.width, config_.request.height,
                  fmt.fmt.pix.width, fmt.fmt.pix.height);
    adjustments += note;
  }
  fourcc_ = fmt.fmt.pix.pixelformat;
  format_ = {fmt.fmt.pix.width, fmt.fmt.pix.height, got, config_.request.frames_per_second};
  stride_ = fmt.fmt.pix.bytesperline != 0 ? fmt.fmt.pix.bytesperline
                                           : fmt.fmt.pix.width * static_cast<std::uint32_t>(hal::bytes_per_pixel(got));

  // Frame rate: the interval 1/fps, as a fraction in thousandths.
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  parm.parm.capture.timeperframe.numerator = 1000;
  parm.parm.capture.timeperframe.denominator =
      static_cast<std::uint32_t>(std::lround(config_.request.frames_per_second * 1000.0));
  if (sys_.ioctl(fd_, VIDIOC_S_PARM, &parm) < 0) {
    warnings_.push_back(path_ + ": the frame rate cannot be set (" + strerrordesc_np(errno) + ")");
  } else if (parm.parm.capture.timeperframe.numerator != 0) {
    const double fps = static_cast<double>(parm.parm.capture.timeperframe.denominator) /
                       static_cast<double>(parm.parm.capture.timeperframe.numerator);
    if (std::abs(fps - config_.request.frames_per_second) > 0.01 * config_.request.frames_per_second) {
      char note[64];
      std::snprintf(note, sizeof note, "rate %.3g -> %.3g fps; ", config_.request.frames_per_second, fps);
      adjustments += note;
    }
    format_.frames_per_second = fps;
  }
  set_controls(adjustments);
  return map_buffers();
}

void V4l2Camera::set_controls(std::string& adjustments) {
  controls_.clear();
  v4l2_queryctrl q{};
  q.id = V4L2_CTRL_FLAG_NEXT_CTRL;
  while (sys_.ioctl(fd_, VIDIOC_QUERYCTRL, &q) == 0) {
    if ((q.flags & V4L2_CTRL_FLAG_DISABLED) == 0 && q.type != V4L2_CTRL_TYPE_CTRL_CLASS) {
      controls_.push_back({q.id, reinterpret_cast<const char*>(q.name), q.minimum, q.maximum, q.step,
                           q.default_value, q.type});
    }
    q.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
  }
  // In kControls order (auto first), then the others as the board gave them.
  std::vector<V4l2ControlSetting> ordered;
  for (const auto& known : kControls) {
    for (const auto& s : config_.controls) {
      if (s.name == known.name) ordered.push_back(s);
    }
  }
  for (const auto& s : config_.controls) {
    if (v4l2_control_id(s.name) == 0) ordered.push_back(s);
  }
  for (const auto& s : ordered) {
    const std::uint32_t id = v4l2_control_id(s.name);
    const auto it = std::find_if(controls_.begin(), controls_.end(), [&](const V4l2ControlInfo& c) {
      return (id != 0 && c.id == id) || (id == 0 && normalised(c.name) == s.name);
    });
    if (it == controls_.end()) {
      warnings_.push_back(path_ + " (" + card_ + ") has no control '" + s.name + "'; left as it is");
      continue;
    }
    std::int64_t value = s.value;
    if (value < it->minimum || value > it->maximum) {
      value = std::clamp(value, it->minimum, it->maximum);
      adjustments += "control " + s.name + " " + std::to_string(s.value) + " -> " + std::to_string(value) + "; ";
    }
    v4l2_control c{};
    c.id = it->id;
    c.value = static_cast<std::int32_t>(value);
    if (sys_.ioctl(fd_, VIDIOC_S_CTRL, &c) < 0) {
      warnings_.push_back(path_ + ": setting '" + s.name + "' failed (" + strerrordesc_np(errno) + ")");
    }
  }
}

hal::Result<void> V4l2Camera::map_buffers() {
  v4l2_requestbuffers req{};
  req.count = config_.buffers;
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (sys_.ioctl(fd_, VIDIOC_REQBUFS, &req) < 0) return errno_error("VIDIOC_REQBUFS", errno);
  if (req.count < 2) {
    return hal::Error::format(hal::ErrorCode::not_supported, name(), "%s gave %u buffers; streaming needs 2 or more",
                              path_.c_str(), req.count);
  }
  if (req.count != config_.buffers) {
    warnings_.push_back(path_ + ": " + std::to_string(config_.buffers) + " buffers asked, the driver gave " +
                        std::to_string(req.count));
  }
  for (std::uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (sys_.ioctl(fd_, VIDIOC_QUERYBUF, &b) < 0) return errno_error("VIDIOC_QUERYBUF", errno);
    void* p = sys_.mmap(b.length, fd_, static_cast<off_t>(b.m.offset));
    if (p == MAP_FAILED) return errno_error("mmap of a buffer of", errno);
    maps_.emplace_back(p, b.length);
    if (sys_.ioctl(fd_, VIDIOC_QBUF, &b) < 0) return errno_error("VIDIOC_QBUF", errno);
  }
  if (format_.pixel_format == hal::PixelFormat::mjpeg) {
    decoded_.assign(static_cast<std::size_t>(format_.width) * format_.height * 3, 0);
    if (decoder_ == nullptr) decoder_ = tjInitDecompress();
  }
  return hal::ok();
}

void V4l2Camera::unmap_and_close() {
  if (fd_ >= 0 && streaming_) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    (void)sys_.ioctl(fd_, VIDIOC_STREAMOFF, &type);
  }
  streaming_ = false;
  for (auto& [p, len] : maps_) (void)sys_.munmap(p, len);
  maps_.clear();
  if (fd_ >= 0) {
    v4l2_requestbuffers req{};
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    (void)sys_.ioctl(fd_, VIDIOC_REQBUFS, &req);  // count 0: free the driver's buffers
    (void)sys_.close(fd_);
  }
  fd_ = -1;
}

hal::Result<hal::ConfigureReport> V4l2Camera::on_configure() {
  unmap_and_close();
  warnings_.clear();
  disconnected_ = false;
  std::string adjustments;
  if (auto opened = open_device(adjustments); !opened) {
    unmap_and_close();
    return opened.error();
  }
  if (adjustments.empty()) return hal::ConfigureReport::valid();
  adjustments.resize(adjustments.size() - 2);  // the last "; "
  return hal::ConfigureReport::adjusted(adjustments);
}

hal::Result<void> V4l2Camera::stream_on() {
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (sys_.ioctl(fd_, VIDIOC_STREAMON, &type) < 0) return errno_error("VIDIOC_STREAMON", errno);
  streaming_ = true;
  have_sequence_ = false;
  return hal::ok();
}

hal::Result<void> V4l2Camera::on_start() { return stream_on(); }

hal::Result<void> V4l2Camera::on_stop() {
  unmap_and_close();
  return hal::ok();
}

// Opens, negotiates and streams again, at most once per reopen_interval; the format must
// come back as it was (the pipeline is set up for it).
hal::Result<void> V4l2Camera::try_reopen() {
  const hal::Timestamp now = monotonic_now();
  if (now < next_reopen_) {
    return hal::Error::format(hal::ErrorCode::disconnected, name(), "%s is gone; next try to reopen it soon",
                              path_.c_str());
  }
  next_reopen_ = now + config_.reopen_interval;
  unmap_and_close();
  const hal::CameraFormat before = format_;
  std::string adjustments;
  if (auto opened = open_device(adjustments); !opened) {
    unmap_and_close();
    return opened.error();
  }
  if (!(format_ == before)) {
    unmap_and_close();
    return hal::Error::format(hal::ErrorCode::device_fault, name(), "%s came back with another format",
                              path_.c_str());
  }
  if (auto on = stream_on(); !on) return on;
  disconnected_ = false;
  ++reopens_;
  return hal::ok();
}

hal::Result<hal::FrameView> V4l2Camera::acquire(hal::Duration timeout) {
  if (auto active = require_active(); !active) return active.error();
  if (disconnected_) {
    if (auto back = try_reopen(); !back) return track(hal::Result<hal::FrameView>(back.error()));
  }
  const hal::Timestamp deadline = monotonic_now() + timeout;
  for (;;) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    if (sys_.ioctl(fd_, VIDIOC_DQBUF, &b) < 0) {
      const int err = errno;
      if (err != EAGAIN) {
        if (err == ENODEV) {
          disconnected_ = true;
          next_reopen_ = monotonic_now() + config_.reopen_interval;
        }
        return track(hal::Result<hal::FrameView>(errno_error("VIDIOC_DQBUF", err)));
      }
      pollfd p{fd_, POLLIN, 0};
      const int ms = remaining_ms(monotonic_now(), deadline);
      const int ready = ms == 0 ? 0 : sys_.poll(&p, 1, ms);
      if (ready < 0 && errno != EINTR) return track(hal::Result<hal::FrameView>(errno_error("poll", errno)));
      if (ready == 0 && monotonic_now() >= deadline) {
        return track(hal::Result<hal::FrameView>(hal::Error::format(
            hal::ErrorCode::timeout, name(), "no frame from %s within %lld ms", path_.c_str(),
            static_cast<long long>(std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count()))));
      }
      if ((p.revents & (POLLERR | POLLHUP)) != 0 && (p.revents & POLLIN) == 0) {
        // vivid and uvcvideo report an unplugged device this way before DQBUF says ENODEV.
        disconnected_ = true;
        next_reopen_ = monotonic_now() + config_.reopen_interval;
        return track(hal::Result<hal::FrameView>(
            hal::Error::format(hal::ErrorCode::disconnected, name(), "%s hung up", path_.c_str())));
      }
      continue;
    }
    if ((b.flags & V4L2_BUF_FLAG_ERROR) != 0) {  // a corrupt frame: give the buffer back
      (void)sys_.ioctl(fd_, VIDIOC_QBUF, &b);
      return track(hal::Result<hal::FrameView>(
          hal::Error::format(hal::ErrorCode::io, name(), "%s delivered a corrupt frame", path_.c_str())));
    }
    if (have_sequence_ && b.sequence > last_sequence_ + 1) dropped_ += b.sequence - last_sequence_ - 1;
    last_sequence_ = b.sequence;
    have_sequence_ = true;
    hal::FrameView v;
    v.width = format_.width;
    v.height = format_.height;
    v.sequence = b.sequence;
    v.buffer_index = b.index;
    v.capture_time = hal::Timestamp::from_ns(static_cast<std::int64_t>(b.timestamp.tv_sec) * 1'000'000'000 +
                                             static_cast<std::int64_t>(b.timestamp.tv_usec) * 1000);
    // The kernel's stamp when it is CLOCK_MONOTONIC and not in the future; else the time
    // of the dequeue. vivid, under emulation, stamps frames up to a frame period ahead of
    // the clock: no frame was captured later than it was handed out.
    const hal::Timestamp dequeued = monotonic_now();
    if ((b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) != V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC || v.capture_time > dequeued) {
      v.capture_time = dequeued;
      ++restamped_;
    }
    const auto* bytes = static_cast<const std::byte*>(maps_[b.index].first);
    if (format_.pixel_format == hal::PixelFormat::mjpeg) {
      const int rc = tjDecompress2(static_cast<tjhandle>(decoder_), reinterpret_cast<const unsigned char*>(bytes),
                                   b.bytesused, decoded_.data(), static_cast<int>(format_.width), 0,
                                   static_cast<int>(format_.height), TJPF_RGB, TJFLAG_FASTDCT);
      (void)sys_.ioctl(fd_, VIDIOC_QBUF, &b);  // decoded: the mapped buffer goes straight back
      if (rc != 0) {
        return track(hal::Result<hal::FrameView>(
            hal::Error::format(hal::ErrorCode::io, name(), "%s: a corrupt MJPEG frame (%s)", path_.c_str(),
                               tjGetErrorStr2(static_cast<tjhandle>(decoder_)))));
      }
      v.data = std::as_bytes(std::span(decoded_));
      v.pixel_format = hal::PixelFormat::rgb24;
      v.stride_bytes = format_.width * 3;
      v.buffer_index = kDecodedBuffer;
    } else {
      v.data = std::span<const std::byte>(bytes, b.bytesused);
      v.pixel_format = format_.pixel_format;
      v.stride_bytes = stride_;
    }
    return track(hal::Result<hal::FrameView>(v));
  }
}

void V4l2Camera::release(const hal::FrameView& frame) {
  if (frame.buffer_index == kDecodedBuffer || fd_ < 0 || frame.buffer_index >= maps_.size()) return;
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  b.index = frame.buffer_index;
  (void)sys_.ioctl(fd_, VIDIOC_QBUF, &b);
}

}  // namespace touchline::drivers
