// The libgpiod 1.6 backend of the GPIO seam (gpio.hpp): the kernel's v1 GPIO uAPI.
//
// Kernel 6.1's v1 uAPI stamps an edge in its hard interrupt handler with ktime_get_ns(),
// CLOCK_MONOTONIC, the clock of hal::Timestamp; the edge's direction is the line's
// logical level read in the interrupt thread a moment later (so two quick edges can both
// say "rising"). The kernel keeps 16 events per line and drops newer ones beyond.

#include <dirent.h>
#include <fcntl.h>
#include <gpiod.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "touchline/drivers/gpio.hpp"

namespace touchline::drivers {

namespace {

using hal::ErrorCode;

struct ChipCloser {
  void operator()(gpiod_chip* c) const { gpiod_chip_close(c); }
};
using ChipPtr = std::unique_ptr<gpiod_chip, ChipCloser>;

class GpiodV1Line final : public GpioLine {
 public:
  GpiodV1Line(ChipPtr chip, gpiod_line* line, int fd, std::string what)
      : chip_(std::move(chip)), line_(line), fd_(fd), what_(std::move(what)) {}
  ~GpiodV1Line() override { gpiod_line_release(line_); }  // then the chip closes
  GpiodV1Line(const GpiodV1Line&) = delete;
  GpiodV1Line& operator=(const GpiodV1Line&) = delete;

  int event_fd() const override { return fd_; }

  hal::Result<std::size_t> read_events(std::span<GpioEvent> out) override {
    if (fd_ < 0) return hal::Error(ErrorCode::invalid_argument, what_, "an output line has no events");
    std::size_t got = 0;
    std::array<gpiod_line_event, 16> batch;  // the kernel's FIFO holds 16
    while (got < out.size()) {
      const auto want = static_cast<unsigned>(std::min(batch.size(), out.size() - got));
      const int n = gpiod_line_event_read_fd_multiple(fd_, batch.data(), want);
      if (n < 0) {
        if (errno == EAGAIN || errno == EWOULDBLOCK) break;  // the fd is non-blocking: nothing waits
        return os_error("reading events", errno);
      }
      for (int i = 0; i < n; ++i) {
        const auto& e = batch[static_cast<std::size_t>(i)];
        out[got++] = {e.event_type == GPIOD_LINE_EVENT_RISING_EDGE,
                      hal::Timestamp::from_ns(static_cast<std::int64_t>(e.ts.tv_sec) * 1'000'000'000 + e.ts.tv_nsec)};
      }
      if (static_cast<unsigned>(n) < want) break;
    }
    return got;
  }

  hal::Result<bool> get() override {
    const int v = gpiod_line_get_value(line_);
    if (v < 0) return os_error("reading the level", errno);
    return v != 0;
  }

  hal::Result<void> set(bool active) override {
    if (fd_ >= 0) return hal::Error(ErrorCode::invalid_argument, what_, "an input line cannot be set");
    if (gpiod_line_set_value(line_, active ? 1 : 0) < 0) return os_error("setting the level", errno);
    return hal::ok();
  }

 private:
  hal::Error os_error(const char* doing, int e) const {
    // ENODEV: the chip went away (a USB GPIO adapter unplugged, gpio-sim's chip removed).
    return hal::Error::format(e == ENODEV ? ErrorCode::disconnected : ErrorCode::io, what_, "%s: %s", doing,
                              std::strerror(e));
  }

  ChipPtr chip_;
  gpiod_line* line_;
  int fd_;  // the event fd of an input, -1 for an output
  std::string what_;
};

// Every /dev/gpiochipN, opened, with what it says about itself. A chip that cannot be
// opened (permission) is listed with the reason as its label.
struct OpenChips {
  std::vector<GpioChipInfo> info;
  std::vector<ChipPtr> chips;  // null where the open failed
  std::vector<int> open_errno;
};

OpenChips open_all_chips() {
  OpenChips all;
  std::vector<std::string> names;
  if (DIR* d = opendir("/dev")) {
    while (const dirent* e = readdir(d)) {
      if (std::strncmp(e->d_name, "gpiochip", 8) == 0) names.emplace_back(e->d_name);
    }
    closedir(d);
  }
  // gpiochip2 before gpiochip10.
  std::sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) {
    return a.size() != b.size() ? a.size() < b.size() : a < b;
  });
  for (const auto& n : names) {
    ChipPtr chip(gpiod_chip_open(("/dev/" + n).c_str()));
    GpioChipInfo info{n, {}, {}};
    all.open_errno.push_back(chip ? 0 : errno);
    if (chip) {
      info.label = gpiod_chip_label(chip.get());
      const unsigned count = gpiod_chip_num_lines(chip.get());
      for (unsigned i = 0; i < count; ++i) {
        gpiod_line* l = gpiod_chip_get_line(chip.get(), i);
        const char* name = l ? gpiod_line_name(l) : nullptr;
        info.line_names.emplace_back(name ? name : "");
      }
    } else {
      info.label = std::string("cannot open: ") + std::strerror(errno);
    }
    all.info.push_back(std::move(info));
    all.chips.push_back(std::move(chip));
  }
  return all;
}

int request_flags(const GpioLineSpec& spec) {
  int flags = spec.active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
  switch (spec.bias) {
    case GpioBias::as_is: break;
    case GpioBias::disable: flags |= GPIOD_LINE_REQUEST_FLAG_BIAS_DISABLE; break;
    case GpioBias::pull_up: flags |= GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_UP; break;
    case GpioBias::pull_down: flags |= GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_DOWN; break;
  }
  return flags;
}

class GpiodV1Backend final : public GpioBackend {
 public:
  hal::Result<GpioRequest> request(const GpioLineSpec& spec, GpioDirection direction, bool initial_active) override {
    auto all = open_all_chips();
    // A path may be a udev link to the chip (/dev/gpio-header -> gpiochip0): name the chip
    // it points to.
    std::string chip_name = spec.chip;
    if (chip_name.starts_with("/")) {
      std::error_code ec;
      const auto target = std::filesystem::canonical(chip_name, ec);
      if (!ec) chip_name = target.string();
    }
    auto index = find_gpio_chip(chip_name, spec.line, all.info);
    if (!index) return index.error();
    const auto& info = all.info[*index];
    ChipPtr chip = std::move(all.chips[*index]);
    if (!chip) {
      const int e = all.open_errno[*index];
      if (e == EACCES || e == EPERM) {
        return hal::Error::format(ErrorCode::io, info.name,
                                  "permission denied on /dev/%s: add the user to group gpio (or a udev rule)",
                                  info.name.c_str());
      }
      return hal::Error::format(ErrorCode::io, info.name, "cannot open /dev/%s: %s", info.name.c_str(),
                                std::strerror(e));
    }
    auto offset = find_gpio_line(info, spec.line);
    if (!offset) return offset.error();
    std::string what = describe_gpio_line(info, *offset);
    gpiod_line* line = gpiod_chip_get_line(chip.get(), *offset);
    if (!line) return hal::Error::format(ErrorCode::io, what, "cannot get the line: %s", std::strerror(errno));

    gpiod_line_request_config config{};
    config.consumer = spec.consumer.c_str();
    config.request_type =
        direction == GpioDirection::input ? GPIOD_LINE_REQUEST_EVENT_BOTH_EDGES : GPIOD_LINE_REQUEST_DIRECTION_OUTPUT;
    config.flags = request_flags(spec);
    if (gpiod_line_request(line, &config, initial_active ? 1 : 0) < 0) {
      return request_error(line, spec, what, errno);
    }
    int fd = -1;
    if (direction == GpioDirection::input) {
      fd = gpiod_line_event_get_fd(line);
      // read_events must never block: the control loop polls, it does not wait.
      const int fl = fd >= 0 ? fcntl(fd, F_GETFL) : -1;
      if (fl < 0 || fcntl(fd, F_SETFL, fl | O_NONBLOCK) < 0) {
        const int e = errno;
        gpiod_line_release(line);
        return hal::Error::format(ErrorCode::io, what, "cannot make its event fd non-blocking: %s", std::strerror(e));
      }
    }
    return GpioRequest{std::make_unique<GpiodV1Line>(std::move(chip), line, fd, what), std::move(what)};
  }

 private:
  static hal::Error request_error(gpiod_line* line, const GpioLineSpec& spec, const std::string& what, int e) {
    if (e == EBUSY) {
      const char* holder = gpiod_line_update(line) == 0 ? gpiod_line_consumer(line) : nullptr;
      return hal::Error::format(ErrorCode::io, what, "busy: held by '%s' (gpioinfo shows who)",
                                holder ? holder : "another program");
    }
    if (spec.bias != GpioBias::as_is && (e == EINVAL || e == EOPNOTSUPP || e == ENOTSUP)) {
      // Bias flags came with Linux 5.5; older kernels and drivers without bias refuse them.
      return hal::Error::format(ErrorCode::not_supported, what,
                                "the kernel refused bias %s (%s): it needs Linux 5.5+ and a driver with bias; "
                                "use bias = \"as-is\"",
                                std::string(to_string(spec.bias)).c_str(), std::strerror(e));
    }
    if (e == EACCES || e == EPERM) return hal::Error(ErrorCode::io, what, "permission denied: add the user to group gpio");
    return hal::Error::format(ErrorCode::io, what, "request refused: %s", std::strerror(e));
  }
};

}  // namespace

GpioBackend& libgpiod_backend() {
  static GpiodV1Backend backend;
  return backend;
}

}  // namespace touchline::drivers
