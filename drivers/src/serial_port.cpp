#include "touchline/drivers/serial_port.hpp"

#include <fcntl.h>
#include <linux/serial.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>

#include "line_speed.hpp"
#include "touchline/drivers/ftdi_latency.hpp"
#include "touchline/drivers/usb_hotplug.hpp"

namespace touchline::drivers {

namespace {

using hal::ErrorCode;

// strerrordesc_np: the plain English text, without locale look-up or allocation (strerror
// may do both), so error paths in the control loop stay allocation-free.
const char* describe_errno(int error_number) {
  const char* text = strerrordesc_np(error_number);
  return text != nullptr ? text : "unknown error";
}

// The <termios.h> constant for a rate, where there is one. Others go through termios2.
std::optional<speed_t> standard_speed(std::uint32_t baud) {
  switch (baud) {
    case 50: return B50;
    case 75: return B75;
    case 110: return B110;
    case 134: return B134;
    case 150: return B150;
    case 200: return B200;
    case 300: return B300;
    case 600: return B600;
    case 1200: return B1200;
    case 1800: return B1800;
    case 2400: return B2400;
    case 4800: return B4800;
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 500000: return B500000;
    case 576000: return B576000;
    case 921600: return B921600;
    case 1000000: return B1000000;
    case 1152000: return B1152000;
    case 1500000: return B1500000;
    case 2000000: return B2000000;
    case 2500000: return B2500000;
    case 3000000: return B3000000;
    case 3500000: return B3500000;
    case 4000000: return B4000000;
    default: return std::nullopt;
  }
}

// A UART samples each bit in the middle, so over the ten bits of a frame the two ends
// may drift apart by less than half a bit: about 5% in all, shared by both ends. A
// driver that misses the asked rate by more than this cannot talk to the device.
constexpr double kMaxRateErrorPercent = 3.0;

// poll() counts whole milliseconds. Rounding the remaining time up means poll never
// returns before the deadline; it may overrun it by under 1 ms.
int poll_timeout_ms(hal::Timestamp now, hal::Timestamp deadline) {
  const std::int64_t remaining_ns = deadline.ns - now.ns;
  if (remaining_ns <= 0) return 0;
  const std::int64_t ms = (remaining_ns + 999'999) / 1'000'000;
  return static_cast<int>(std::min<std::int64_t>(ms, INT_MAX));
}

double milliseconds(hal::Duration d) { return static_cast<double>(d.count()) * 1e-6; }

std::string format_note(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string format_note(const char* fmt, ...) {
  char text[320];
  va_list args;
  va_start(args, fmt);
  const int n = std::vsnprintf(text, sizeof text, fmt, args);
  va_end(args);
  if (n <= 0) return {};
  return std::string(text, std::min(static_cast<std::size_t>(n), sizeof text - 1));
}

const char* file_kind(mode_t mode) {
  if (S_ISREG(mode)) return "a regular file";
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISBLK(mode)) return "a block device";
  return "not a character device";
}

bool gone(int error_number) {
  return error_number == ENOENT || error_number == ENOTDIR || error_number == ENODEV || error_number == ENXIO;
}

}  // namespace

hal::Duration SerialPort::write_budget(std::size_t bytes, std::uint32_t baud) {
  return hal::wire_time(bytes, baud) + kWriteMargin;
}

hal::Result<std::unique_ptr<SerialPort>> SerialPort::open(const SerialOptions& options) {
  if (options.path.empty()) return hal::Error(ErrorCode::invalid_argument, "serial port", "no device path given");
  if (options.baud == 0) return hal::Error(ErrorCode::invalid_argument, options.path, "baud rate 0");
  if (options.ftdi_latency_timer_ms < 0 || options.ftdi_latency_timer_ms > 255) {
    return hal::Error::format(ErrorCode::invalid_argument, options.path,
                              "FTDI latency timer %d ms: the chip takes 1..255 (0 leaves it alone)",
                              options.ftdi_latency_timer_ms);
  }
  std::unique_ptr<SerialPort> port(new SerialPort(options));
  if (is_usb_name(options.path)) {
    auto name = parse_usb_name(options.path);
    if (!name) return name.error();
    port->usb_monitor_ = options.usb_monitor != nullptr ? options.usb_monitor : &UsbHotplugMonitor::system();
    port->watch_ = port->usb_monitor_->watch(*name);
  }
  if (auto opened = port->open_device(); !opened) return opened.error();
  return port;
}

SerialPort::~SerialPort() { close_device(); }

hal::Result<void> SerialPort::reopen() {
  close_device();
  return open_device();
}

hal::Result<void> SerialPort::resolve_usb_name() {
  // While the monitor has seen no change since the last failed look, and the device is
  // not there, looking again is pointless: say so without touching libusb or sysfs
  // (this is what a lost port's reopen in the control loop costs until it is back).
  const std::uint64_t generation = watch_->generation();
  if (usb_failed_ && generation == failed_generation_ && !watch_->present()) {
    return hal::Error(ErrorCode::disconnected, options_.path, "not plugged in; waiting for the hot-plug monitor to see it");
  }
  auto nodes = usb_monitor_->resolve(watch_->name(), UsbNodeKind::serial);
  if (!nodes) {
    usb_failed_ = true;
    failed_generation_ = generation;
    return nodes.error();
  }
  usb_failed_ = false;
  path_ = nodes->front();
  return hal::ok();
}

hal::Result<void> SerialPort::open_device() {
  warnings_.clear();
  baud_in_effect_ = 0;
  if (watch_) {
    if (auto resolved = resolve_usb_name(); !resolved) return resolved;
  }
  const std::string& path = path_;

  // Look before opening: opening a character device can have effects of its own (a
  // watchdog starts counting), so only ttys get that far.
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) {
    const int e = errno;
    if (gone(e)) {
      return hal::Error::format(ErrorCode::disconnected, path, "no such device (%s): not plugged in, or not back yet",
                                describe_errno(e));
    }
    return os_error("stat", e);
  }
  if (!S_ISCHR(info.st_mode)) {
    return hal::Error::format(ErrorCode::invalid_argument, path, "not a serial port: %s", file_kind(info.st_mode));
  }

  // O_NOCTTY: a robot process must not get the port as its controlling terminal (a hangup
  // would send it SIGHUP). O_NONBLOCK: every wait is our poll() with a deadline.
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int e = errno;
    if (gone(e)) {
      return hal::Error::format(ErrorCode::disconnected, path, "no such device (%s)", describe_errno(e));
    }
    if (e == EBUSY) {
      return hal::Error(ErrorCode::io, path, "busy: in exclusive use by another program (fuser -v, lsof; ModemManager?)");
    }
    if (e == EACCES || e == EPERM) {
      return hal::Error(ErrorCode::io, path, "permission denied: add the user to group dialout (or a udev rule)");
    }
    return os_error("open", e);
  }
  fd_ = fd;

  if (!::isatty(fd_)) {
    close_device();
    return hal::Error(ErrorCode::invalid_argument, path, "not a serial port: a character device that is not a tty");
  }

  if (options_.exclusive) {
    // Three locks, because each misses something. TIOCEXCL makes the kernel refuse
    // other opens, but not to a process with CAP_SYS_ADMIN (root), which the robot may
    // be; so we also refuse a port that another holder already made exclusive
    // (TIOCGEXCL), and take an flock, which root cannot pass either (pyserial's
    // exclusive=True uses flock, so it and we keep out of each other's way).
    int already_exclusive = 0;
    if (::ioctl(fd_, TIOCGEXCL, &already_exclusive) == 0 && already_exclusive != 0) {
      close_device();
      return hal::Error(ErrorCode::io, path, "busy: another program holds it with TIOCEXCL (fuser -v, lsof)");
    }
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int e = errno;
      close_device();
      if (e == EWOULDBLOCK) {
        return hal::Error(ErrorCode::io, path, "busy: another process holds its flock (fuser -v, lsof)");
      }
      return os_error("flock", e);
    }
    if (::ioctl(fd_, TIOCEXCL) != 0) {
      const int e = errno;
      close_device();
      return os_error("TIOCEXCL", e);
    }
    holds_exclusive_ = true;
  }

  if (auto line = configure_line(); !line) {
    close_device();
    return line;
  }
  if (options_.low_latency) configure_low_latency();
  if (options_.ftdi_latency_timer_ms > 0) {
    (void)apply_ftdi_latency_timer(path, options_.ftdi_latency_timer_ms, warnings_, options_.sysfs_root);
  }
  // Whatever came in before the line was ours (at another rate, perhaps) is noise.
  ::tcflush(fd_, TCIOFLUSH);
  return hal::ok();
}

hal::Result<void> SerialPort::configure_line() {
  const std::string& path = path_;
  termios line{};
  if (::tcgetattr(fd_, &line) != 0) return os_error("tcgetattr", errno);

  // Raw mode by hand (cfmakeraw, plus what it leaves): every byte passes unchanged in
  // both directions. No CR/NL mapping, no XON/XOFF (0x11 and 0x13 are data here), no
  // signals from 0x03, no echo, no line editing, no parity stripping.
  line.c_iflag &= ~(IGNBRK | BRKINT | IGNPAR | PARMRK | INPCK | ISTRIP | INLCR | IGNCR | ICRNL | IUCLC | IXON |
                    IXANY | IXOFF | IMAXBEL);
  line.c_oflag &= ~OPOST;
  line.c_lflag &= ~(ISIG | ICANON | ECHO | ECHOE | ECHOK | ECHONL | ECHOCTL | ECHOPRT | ECHOKE | IEXTEN | NOFLSH |
                    TOSTOP);
  // 8N1, no hardware flow control. CLOCAL: the modem lines do not matter (an adapter
  // without DCD must not block or hang up). CREAD: receive.
  line.c_cflag &= ~(CSIZE | PARENB | PARODD | CMSPAR | CSTOPB | CRTSCTS);
  line.c_cflag |= CS8 | CLOCAL | CREAD;
  // read() returns at once with what is there; read_some does the waiting with poll().
  line.c_cc[VMIN] = 0;
  line.c_cc[VTIME] = 0;

  const std::optional<speed_t> standard = standard_speed(options_.baud);
  if (standard) {
    ::cfsetispeed(&line, *standard);
    ::cfsetospeed(&line, *standard);
  }
  // (Any other rate keeps the old rate code here and gets BOTHER just below.)
  if (::tcsetattr(fd_, TCSANOW, &line) != 0) return os_error("tcsetattr", errno);

  // tcsetattr succeeds if any of the changes was taken: look at what the driver kept.
  termios taken{};
  if (::tcgetattr(fd_, &taken) != 0) return os_error("tcgetattr", errno);
  const tcflag_t framing = CSIZE | PARENB | CSTOPB | CRTSCTS;
  if ((taken.c_cflag & framing) != CS8 || (taken.c_lflag & (ICANON | ECHO | ISIG)) != 0 ||
      (taken.c_iflag & (IXON | ICRNL)) != 0 || taken.c_cc[VMIN] != 0 || taken.c_cc[VTIME] != 0) {
    return hal::Error(ErrorCode::not_supported, path, "the driver did not take raw 8N1 without flow control");
  }

  if (!standard) {
    if (const int e = detail::set_custom_line_speed(fd_, options_.baud); e != 0) {
      if (e == EINVAL || e == ENOTTY) {
        return hal::Error::format(ErrorCode::not_supported, path, "the driver takes no custom rate (%u baud): %s",
                                  options_.baud, describe_errno(e));
      }
      return os_error("TCSETS2", e);
    }
  }

  std::uint32_t reported = 0;
  if (const int e = detail::read_line_speed(fd_, reported); e != 0 || reported == 0) {
    warnings_.push_back(format_note("%s: could not read the line rate back (%s); assuming %u baud", path.c_str(),
                                    e != 0 ? describe_errno(e) : "it reads 0", options_.baud));
    baud_in_effect_ = options_.baud;
    return hal::ok();
  }
  baud_in_effect_ = reported;
  if (reported != options_.baud) {
    const double off_percent =
        100.0 * std::abs(static_cast<double>(reported) - static_cast<double>(options_.baud)) / options_.baud;
    if (off_percent > kMaxRateErrorPercent) {
      return hal::Error::format(ErrorCode::not_supported, path,
                                "asked for %u baud, the driver set %u (%.1f%% off): it cannot make this rate",
                                options_.baud, reported, off_percent);
    }
    warnings_.push_back(format_note("%s: asked for %u baud, the driver set %u (%.2f%% off)", path.c_str(),
                                    options_.baud, reported, off_percent));
  }
  return hal::ok();
}

void SerialPort::configure_low_latency() {
  const std::string& path = path_;
  serial_struct settings{};
  if (::ioctl(fd_, TIOCGSERIAL, &settings) != 0) {
    // ENOTTY: a driver without serial settings (a pty, some USB CDC devices) has no
    // latency to lower, so there is nothing to warn about.
    if (errno != ENOTTY) {
      warnings_.push_back(format_note("%s: low-latency mode unavailable (TIOCGSERIAL: %s)", path.c_str(),
                                      describe_errno(errno)));
    }
    return;
  }
  if ((settings.flags & ASYNC_LOW_LATENCY) != 0) return;
  // ASYNC_LOW_LATENCY is one of the flags an unprivileged user may set. On ftdi_sio it
  // also programs the chip's latency timer to 1 ms.
  settings.flags |= ASYNC_LOW_LATENCY;
  if (::ioctl(fd_, TIOCSSERIAL, &settings) != 0) {
    warnings_.push_back(
        format_note("%s: could not set low-latency mode (TIOCSSERIAL: %s)", path.c_str(), describe_errno(errno)));
  }
}

void SerialPort::close_device() {
  if (fd_ < 0) return;
  // The kernel keeps TIOCEXCL on the tty, not on our file: where the tty outlives our
  // close (a pty whose master stays open, a console), a later unprivileged open, even
  // our own reopen(), would get EBUSY. So give it back. (The flock goes with the fd.)
  if (holds_exclusive_) ::ioctl(fd_, TIOCNXCL);
  holds_exclusive_ = false;
  ::close(fd_);
  fd_ = -1;
}

bool SerialPort::hung_up() const {
  // POLLHUP and POLLERR are reported whatever is asked for.
  pollfd state{fd_, 0, 0};
  return ::poll(&state, 1, 0) > 0 && (state.revents & (POLLHUP | POLLERR)) != 0;
}

hal::Error SerialPort::hangup_error() const {
  return hal::Error(ErrorCode::disconnected, path_,
                    "hung up (adapter unplugged, or the other end closed); reopen() when it is back");
}

hal::Error SerialPort::os_error(const char* operation, int error_number) const {
  // A tty that hangs up (USB adapter unplugged) answers EIO from then on; ENODEV and
  // ENXIO say the device is gone outright.
  if (error_number == ENODEV || error_number == ENXIO || (error_number == EIO && fd_ >= 0 && hung_up())) {
    return hal::Error::format(ErrorCode::disconnected, path_, "device gone (%s: %s); reopen() when it is back",
                              operation, describe_errno(error_number));
  }
  return hal::Error::format(ErrorCode::io, path_, "%s: %s", operation, describe_errno(error_number));
}

hal::Result<void> SerialPort::write_all(std::span<const std::uint8_t> bytes) {
  if (fd_ < 0) return hal::Error(ErrorCode::disconnected, path_, "not open (a reopen failed); reopen() it");
  const hal::Timestamp start = now();
  const hal::Timestamp deadline = start + write_budget(bytes.size(), baud_in_effect_);
  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + written, bytes.size() - written);
    if (n > 0) {
      written += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN) return os_error("write", errno);

    // The driver's buffer is full: wait for room, but not past the deadline.
    pollfd room{fd_, POLLOUT, 0};
    const int ready = ::poll(&room, 1, poll_timeout_ms(now(), deadline));
    if (ready < 0) {
      if (errno == EINTR) continue;
      return os_error("poll", errno);
    }
    if (ready == 0) {
      if (now() < deadline) continue;
      return hal::Error::format(ErrorCode::timeout, path_,
                                "write timed out after %.1f ms with %zu of %zu bytes taken (output not draining)",
                                milliseconds(now() - start), written, bytes.size());
    }
    if ((room.revents & POLLNVAL) != 0) return hal::Error(ErrorCode::io, path_, "poll: not an open file");
    if ((room.revents & (POLLHUP | POLLERR)) != 0) return hangup_error();
  }
  return hal::ok();
}

hal::Result<std::size_t> SerialPort::read_some(std::span<std::uint8_t> into, hal::Timestamp deadline) {
  if (fd_ < 0) return hal::Error(ErrorCode::disconnected, path_, "not open (a reopen failed); reopen() it");
  if (into.empty()) return std::size_t{0};
  const hal::Timestamp start = now();
  for (;;) {
    pollfd input{fd_, POLLIN, 0};
    const int ready = ::poll(&input, 1, poll_timeout_ms(now(), deadline));
    if (ready < 0) {
      if (errno == EINTR) continue;
      return os_error("poll", errno);
    }
    if (ready == 0) {
      if (now() < deadline) continue;  // not expected (poll's timeout is rounded up), but cheap to be sure
      return hal::Error::format(ErrorCode::timeout, path_, "read timed out: nothing in %.1f ms",
                                milliseconds(now() - start));
    }
    if ((input.revents & POLLNVAL) != 0) return hal::Error(ErrorCode::io, path_, "poll: not an open file");
    if ((input.revents & POLLIN) != 0) {
      const ssize_t n = ::read(fd_, into.data(), into.size());
      if (n > 0) return static_cast<std::size_t>(n);
      if (n < 0) {
        if (errno == EINTR || errno == EAGAIN) continue;
        return os_error("read", errno);
      }
      // With VMIN=0 read() also returns 0 when there is simply nothing, but poll said
      // there was something: this 0 is end of file, a tty that hung up.
      return hangup_error();
    }
    if ((input.revents & (POLLHUP | POLLERR)) != 0) return hangup_error();
  }
}

void SerialPort::discard_input() {
  if (fd_ >= 0) ::tcflush(fd_, TCIFLUSH);
}

}  // namespace touchline::drivers
