#include "touchline/mocks/dxl_pty_emulator.hpp"

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <sys/eventfd.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstring>
#include <system_error>
#include <utility>

#include "monotonic_time.hpp"

namespace touchline::mocks {
namespace {

constexpr std::string_view kDevice = "dxl emulator pty";

hal::Error os_error(const char* what, int error_number) {
  return hal::Error::format(hal::ErrorCode::io, kDevice, "%s: %s", what, std::strerror(error_number));
}

void close_fd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

// Raw, as a serial line to servos must be: no echo (the controller would read its own
// instruction back), no CR/NL mapping, no XON/XOFF (0x11 and 0x13 are data), no signals.
// A pty pair has one termios, the slave's, applied to both directions.
bool make_raw(int fd) {
  termios settings{};
  if (::tcgetattr(fd, &settings) != 0) return false;
  ::cfmakeraw(&settings);
  settings.c_cflag |= CLOCAL | CREAD;
  settings.c_cc[VMIN] = 0;
  settings.c_cc[VTIME] = 0;
  return ::tcsetattr(fd, TCSANOW, &settings) == 0;
}

bool set_flags(int fd, int descriptor_flags, int status_flags) {
  const int fd_flags = ::fcntl(fd, F_GETFD);
  const int fl_flags = ::fcntl(fd, F_GETFL);
  return fd_flags >= 0 && fl_flags >= 0 && ::fcntl(fd, F_SETFD, fd_flags | descriptor_flags) == 0 &&
         ::fcntl(fd, F_SETFL, fl_flags | status_flags) == 0;
}

// Where `link` points, or "" when it is not a symlink.
std::string link_target(const std::string& link) {
  std::string target(PATH_MAX, '\0');
  const ssize_t n = ::readlink(link.c_str(), target.data(), target.size());
  if (n < 0) return {};
  target.resize(static_cast<std::size_t>(n));
  return target;
}

}  // namespace

hal::Result<std::unique_ptr<PtyEmulator>> PtyEmulator::start(std::unique_ptr<DxlBusEmulator> bus,
                                                             std::string link_path) {
  if (bus == nullptr) return hal::Error(hal::ErrorCode::invalid_argument, kDevice, "no emulator given");
  std::unique_ptr<PtyEmulator> pty(new PtyEmulator(std::move(bus)));
  std::array<char, 128> slave_name{};
  if (::openpty(&pty->master_fd_, &pty->slave_fd_, slave_name.data(), nullptr, nullptr) != 0) {
    return os_error("openpty", errno);
  }
  pty->path_ = slave_name.data();
  // The master never blocks the serving thread (a full slave buffer drops the reply, as a
  // servo's reply to nobody is lost); neither descriptor leaks into child processes.
  if (!set_flags(pty->master_fd_, FD_CLOEXEC, O_NONBLOCK) || !set_flags(pty->slave_fd_, FD_CLOEXEC, 0)) {
    return os_error("fcntl on the pty", errno);
  }
  if (!make_raw(pty->slave_fd_)) return os_error("raw mode on the pty", errno);
  pty->wake_fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (pty->wake_fd_ < 0) return os_error("eventfd", errno);

  if (!link_path.empty()) {
    struct stat existing {};
    if (::lstat(link_path.c_str(), &existing) == 0) {
      if (!S_ISLNK(existing.st_mode)) {
        return hal::Error::format(hal::ErrorCode::io, kDevice, "%s exists and is not a symbolic link; not replaced",
                                  link_path.c_str());
      }
      if (::unlink(link_path.c_str()) != 0) return os_error(link_path.c_str(), errno);
    }
    if (::symlink(pty->path_.c_str(), link_path.c_str()) != 0) return os_error(link_path.c_str(), errno);
    pty->link_path_ = std::move(link_path);
  }

  try {
    pty->thread_ = std::thread([raw = pty.get()] { raw->serve(); });
  } catch (const std::system_error& e) {
    return hal::Error::format(hal::ErrorCode::io, kDevice, "cannot start the serving thread: %s", e.what());
  }
  return pty;
}

hal::Result<std::unique_ptr<PtyEmulator>> PtyEmulator::serve_tty(std::unique_ptr<DxlBusEmulator> bus,
                                                                 const std::string& tty_path) {
  if (bus == nullptr) return hal::Error(hal::ErrorCode::invalid_argument, kDevice, "no emulator given");
  std::unique_ptr<PtyEmulator> tty(new PtyEmulator(std::move(bus)));
  tty->master_fd_ = ::open(tty_path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (tty->master_fd_ < 0) return os_error(tty_path.c_str(), errno);
  tty->path_ = tty_path;
  tty->served_tty_ = true;
  if (!make_raw(tty->master_fd_)) return os_error("raw mode on the tty", errno);
  tty->wake_fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (tty->wake_fd_ < 0) return os_error("eventfd", errno);
  try {
    tty->thread_ = std::thread([raw = tty.get()] { raw->serve(); });
  } catch (const std::system_error& e) {
    return hal::Error::format(hal::ErrorCode::io, kDevice, "cannot start the serving thread: %s", e.what());
  }
  return tty;
}

PtyEmulator::~PtyEmulator() { stop(); }

void PtyEmulator::stop() {
  if (!stopping_.exchange(true) && thread_.joinable()) {
    const std::uint64_t one = 1;
    (void)!::write(wake_fd_, &one, sizeof one);
  }
  if (thread_.joinable()) thread_.join();
  close_fd(master_fd_);
  close_fd(slave_fd_);
  close_fd(wake_fd_);
  // Only our own link: someone may have pointed the name elsewhere since.
  if (!link_path_.empty() && link_target(link_path_) == path_) ::unlink(link_path_.c_str());
  link_path_.clear();
}

void PtyEmulator::write_due_replies() {
  for (;;) {
    const std::size_t n = bus_->take_replies(reply_bytes_, detail::monotonic_now());
    if (n == 0) return;
    std::size_t written = 0;
    while (written < n) {
      const ssize_t w = ::write(master_fd_, reply_bytes_.data() + written, n - written);
      if (w > 0) {
        written += static_cast<std::size_t>(w);
      } else if (w < 0 && errno == EINTR) {
        continue;
      } else {
        break;  // EAGAIN: nobody reads the slave and its buffer is full; the rest is lost
      }
    }
  }
}

// A hung-up tty stays hung up for the descriptor that saw it (a gadget's ttyGS0 after the
// host side unplugged): only a new open gets the line back.
void PtyEmulator::reopen_tty() {
  close_fd(master_fd_);
  master_fd_ = ::open(path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (master_fd_ >= 0 && !make_raw(master_fd_)) close_fd(master_fd_);
}

void PtyEmulator::serve() {
  std::array<std::uint8_t, 1024> received{};
  while (!stopping_.load()) {
    const hal::Timestamp now = detail::monotonic_now();
    bus_->advance(now);
    write_due_replies();

    // Sleep until the next reply is due, or one idle step; ppoll takes nanoseconds, so a
    // reply goes out at its due time plus the scheduler's wake-up latency, not a millisecond later.
    hal::Duration wait = kIdleStep;
    if (const std::optional<hal::Timestamp> next = bus_->next_reply_time()) {
      wait = std::clamp(*next - detail::monotonic_now(), hal::Duration{0}, kIdleStep);
    }
    const timespec timeout{static_cast<time_t>(wait.count() / 1'000'000'000),
                           static_cast<long>(wait.count() % 1'000'000'000)};
    std::array<pollfd, 2> fds{{{master_fd_, POLLIN, 0}, {wake_fd_, POLLIN, 0}}};
    const int ready = ::ppoll(fds.data(), fds.size(), &timeout, nullptr);
    if (ready < 0) continue;  // EINTR
    if (served_tty_ && master_fd_ < 0) {
      detail::sleep_until_monotonic(detail::monotonic_now() + kIdleStep);
      reopen_tty();
      continue;
    }
    if ((fds[0].revents & POLLIN) != 0) {
      const ssize_t n = ::read(master_fd_, received.data(), received.size());
      if (n > 0) {
        bus_->receive(std::span<const std::uint8_t>(received.data(), static_cast<std::size_t>(n)),
                      detail::monotonic_now());
      } else if (served_tty_ && (n == 0 || (errno != EAGAIN && errno != EINTR))) {
        detail::sleep_until_monotonic(detail::monotonic_now() + kIdleStep);
        reopen_tty();
      }
    } else if (served_tty_ && (fds[0].revents & (POLLHUP | POLLERR)) != 0) {
      detail::sleep_until_monotonic(detail::monotonic_now() + kIdleStep);
      reopen_tty();
    } else if ((fds[0].revents & (POLLHUP | POLLERR)) != 0) {
      // A pty: cannot happen while our slave descriptor is open. A served tty: the other
      // end is away (a gadget's host unplugged). Either way, do not spin on it.
      detail::sleep_until_monotonic(detail::monotonic_now() + kIdleStep);
    }
  }
}

}  // namespace touchline::mocks
