#include "touchline/drivers/sysfs_pwm.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

namespace touchline::drivers {

namespace {

namespace fs = std::filesystem;

const char* describe_errno(int e) {
  const char* text = strerrordesc_np(e);
  return text != nullptr ? text : "unknown error";
}

hal::Error pwm_error(hal::ErrorCode code, const std::string& name, const std::string& what) {
  return hal::Error(code, name, what);
}

// Writes `value` and a newline at the start of the file, as sysfs attributes take it.
int write_attribute(int fd, std::int64_t value) {
  char text[24];
  auto [end, ec] = std::to_chars(text, text + sizeof text - 1, value);
  *end++ = '\n';
  const ssize_t n = ::pwrite(fd, text, static_cast<std::size_t>(end - text), 0);
  return n == end - text ? 0 : (n < 0 ? errno : EIO);
}

int write_file(const fs::path& file, const std::string& text) {
  const int fd = ::open(file.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) return errno;
  const ssize_t n = ::pwrite(fd, text.data(), text.size(), 0);
  const int e = n == static_cast<ssize_t>(text.size()) ? 0 : (n < 0 ? errno : EIO);
  ::close(fd);
  return e;
}

std::string read_first_line(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  return line;
}

// "pwmchip0 (2 channels), pwmchip2 (1 channel)", or "none".
std::string list_chips(const fs::path& root) {
  std::string list;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(root, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("pwmchip", 0) != 0) continue;
    const std::string n = read_first_line(entry.path() / "npwm");
    list += (list.empty() ? "" : ", ") + name + " (" + (n.empty() ? "?" : n) + (n == "1" ? " channel)" : " channels)");
  }
  return list.empty() ? "none" : list;
}

}  // namespace

SysfsPwm::SysfsPwm(SysfsPwmConfig config)
    : config_(std::move(config)),
      name_("pwmchip" + std::to_string(config_.chip) + "/pwm" + std::to_string(config_.channel)) {}

SysfsPwm::SysfsPwm(SysfsPwm&& o) noexcept
    : config_(std::move(o.config_)), name_(std::move(o.name_)), duty_fd_(o.duty_fd_),
      exported_by_us_(o.exported_by_us_), fraction_(o.fraction_) {
  o.duty_fd_ = -1;
  o.exported_by_us_ = false;
}

SysfsPwm& SysfsPwm::operator=(SysfsPwm&& o) noexcept {
  if (this != &o) {
    close();
    config_ = std::move(o.config_);
    name_ = std::move(o.name_);
    duty_fd_ = o.duty_fd_;
    exported_by_us_ = o.exported_by_us_;
    fraction_ = o.fraction_;
    o.duty_fd_ = -1;
    o.exported_by_us_ = false;
  }
  return *this;
}

SysfsPwm::~SysfsPwm() { close(); }

void SysfsPwm::close() {
  const fs::path chip = fs::path(config_.root) / ("pwmchip" + std::to_string(config_.chip));
  const fs::path channel = chip / ("pwm" + std::to_string(config_.channel));
  if (duty_fd_ >= 0) {
    (void)write_attribute(duty_fd_, 0);
    ::close(duty_fd_);
    duty_fd_ = -1;
    (void)write_file(channel / "enable", "0\n");
  }
  if (exported_by_us_) {
    (void)write_file(chip / "unexport", std::to_string(config_.channel) + "\n");
    exported_by_us_ = false;
  }
}

hal::Result<SysfsPwm> SysfsPwm::open(const SysfsPwmConfig& config) {
  SysfsPwm pwm(config);
  const std::string& name = pwm.name_;
  if (config.period_ns <= 0) return pwm_error(hal::ErrorCode::invalid_argument, name, "the period must be positive");
  const fs::path chip = fs::path(config.root) / ("pwmchip" + std::to_string(config.chip));
  std::error_code ec;
  if (!fs::is_directory(chip, ec)) {
    return pwm_error(hal::ErrorCode::disconnected, name,
                     "no PWM chip " + chip.string() + "; chips present: " + list_chips(config.root) +
                         " (on a Raspberry Pi, add dtoverlay=pwm-2chan to config.txt)");
  }
  const std::string npwm = read_first_line(chip / "npwm");
  int channels = -1;
  std::from_chars(npwm.data(), npwm.data() + npwm.size(), channels);
  if (channels >= 0 && config.channel >= channels) {
    return pwm_error(hal::ErrorCode::invalid_argument, name,
                     "pwmchip" + std::to_string(config.chip) + " has " + std::to_string(channels) +
                         " channel(s), 0.." + std::to_string(channels - 1) + "; asked for " +
                         std::to_string(config.channel));
  }
  const fs::path channel = chip / ("pwm" + std::to_string(config.channel));
  if (!fs::is_directory(channel, ec)) {
    if (int e = write_file(chip / "export", std::to_string(config.channel) + "\n"); e != 0 && e != EBUSY) {
      return pwm_error(hal::ErrorCode::io, name,
                       "cannot export channel " + std::to_string(config.channel) + " through " +
                           (chip / "export").string() + ": " + describe_errno(e) +
                           (e == EACCES ? " (a udev rule must give the PWM chip to the robot's group)" : ""));
    }
    pwm.exported_by_us_ = true;
  }
  // The kernel makes pwmM at once, but udev changes its owner a little later: wait until
  // the duty file opens for writing, up to export_wait.
  const auto deadline = std::chrono::steady_clock::now() + config.export_wait;
  int fd = -1;
  int last_errno = 0;
  while (true) {
    fd = ::open((channel / "duty_cycle").c_str(), O_WRONLY | O_CLOEXEC);
    if (fd >= 0) break;
    last_errno = errno;
    if (std::chrono::steady_clock::now() >= deadline) {
      return pwm_error(hal::ErrorCode::timeout, name,
                       (channel / "duty_cycle").string() + " did not open for writing within " +
                           std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(config.export_wait).count()) +
                           " ms of the export: " + describe_errno(last_errno));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  pwm.duty_fd_ = fd;
  // Order matters to the kernel: the duty may never exceed the period, and the polarity
  // changes only while disabled.
  auto set = [&](const char* file, const std::string& value) -> hal::Result<void> {
    if (int e = write_file(channel / file, value + "\n"); e != 0) {
      return pwm_error(hal::ErrorCode::io, name, "cannot write '" + value + "' to " + (channel / file).string() + ": " +
                                                     describe_errno(e));
    }
    return {};
  };
  if (int e = write_attribute(fd, 0); e != 0) {
    return pwm_error(hal::ErrorCode::io, name, std::string("cannot set a zero duty: ") + describe_errno(e));
  }
  if (auto r = set("enable", "0"); !r) return r.error();
  if (auto r = set("period", std::to_string(config.period_ns)); !r) return r.error();
  if (auto r = set("polarity", config.inverted ? "inversed" : "normal"); !r) return r.error();
  if (auto r = set("enable", "1"); !r) return r.error();
  return pwm;
}

hal::Result<void> SysfsPwm::set_fraction(double fraction) {
  if (duty_fd_ < 0) return hal::Error(hal::ErrorCode::invalid_argument, name_, "not open");
  fraction = std::isfinite(fraction) ? std::clamp(fraction, 0.0, 1.0) : 0.0;
  const auto duty = static_cast<std::int64_t>(std::llround(fraction * static_cast<double>(config_.period_ns)));
  if (int e = write_attribute(duty_fd_, duty); e != 0) {
    return hal::Error::format(e == ENODEV ? hal::ErrorCode::disconnected : hal::ErrorCode::io, name_,
                              "cannot set the duty: %s", describe_errno(e));
  }
  fraction_ = fraction;
  return {};
}

}  // namespace touchline::drivers
