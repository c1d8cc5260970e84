#include "touchline/drivers/hid_compass.hpp"

#include <cstdio>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "touchline/hal/geometry.hpp"

namespace touchline::drivers {

namespace {
double milliseconds(hal::Duration d) { return hal::to_seconds(d) * 1e3; }

// What is there, for a "not found" message, within what an Error holds: each device in
// full ("046d:c52b Logitech USB Receiver (/dev/hidraw0)") when they fit, else by ids and
// node only, and past that a count of the rest.
std::string present_list(const std::vector<HidDeviceInfo>& devices, std::size_t room) {
  if (devices.empty()) return "none";
  std::string full;
  for (const auto& d : devices) full += (full.empty() ? "" : ", ") + describe(d);
  if (full.size() <= room) return full;
  std::string compact;
  for (std::size_t i = 0; i < devices.size(); ++i) {
    char item[64];
    std::snprintf(item, sizeof item, "%s%04x:%04x (%s)", i == 0 ? "" : ", ", devices[i].vendor_id,
                  devices[i].product_id, devices[i].path.c_str());
    const bool last = i + 1 == devices.size();
    // Room for this one, and unless it is the last, for " and N more" after it.
    if (compact.size() + std::strlen(item) + (last ? 0 : 14) > room) {
      return compact + " and " + std::to_string(devices.size() - i) + " more";
    }
    compact += item;
  }
  return compact;
}
}  // namespace

HidCompass::HidCompass(std::string name, HidSystem& system, const hal::Clock& clock, HidCompassConfig config)
    : Compass(std::move(name)), system_(system), clock_(clock), config_(std::move(config)),
      selector_text_(config_.device.describe()) {}

double HidCompass::field_heading(const hid::Reading& reading, const HidCompassConfig& config) {
  double clockwise_from_true_north = hal::deg_to_rad(reading.heading_deg);
  if (!reading.true_north) clockwise_from_true_north += config.declination_rad;
  clockwise_from_true_north -= config.hard_iron_offset_rad;
  return hal::wrap_angle(config.north_offset_rad - clockwise_from_true_north);
}

hal::Result<void> HidCompass::attach() {
  handle_.reset();
  auto devices = system_.enumerate();
  if (!devices) return error(devices.error().code(), devices.error().message());
  const HidDeviceInfo* found = nullptr;
  for (const auto& d : *devices) {
    if (config_.device.matches(d)) {
      found = &d;
      break;
    }
  }
  if (found == nullptr) {
    const std::string head = "no HID device " + selector_text_ + "; present: ";
    const std::size_t used = name().size() + 2 + head.size();  // "compass: " in front
    const std::size_t room = used < hal::Error::kMessageCapacity ? hal::Error::kMessageCapacity - used : 0;
    return error(hal::ErrorCode::disconnected, head + present_list(*devices, room));
  }
  const HidDeviceInfo device = *found;
  if (config_.layout == HidCompassLayout::hid_sensor) {
    auto descriptor = system_.report_descriptor(device.path);
    if (!descriptor) return error(descriptor.error().code(), descriptor.error().message());
    hid::DescriptorProblem problem;
    auto layout = hid::parse_sensor_descriptor(*descriptor, &problem);
    if (!layout) {
      return hal::Error::format(hal::ErrorCode::not_supported, name(), "%s: report descriptor byte %zu: %.*s",
                                device.path.c_str(), problem.offset, static_cast<int>(problem.what.size()),
                                problem.what.data());
    }
    sensor_ = *layout;
  }
  auto opened = system_.open(device.path);
  if (!opened) return error(opened.error().code(), opened.error().message());
  handle_ = std::move(*opened);
  path_ = device.path;
  return hal::ok();
}

hal::Result<hal::ConfigureReport> HidCompass::on_configure() {
  if (!(config_.noise_std_rad >= 0.0)) return error(hal::ErrorCode::invalid_argument, "noise std must be >= 0");
  if (config_.stale_after <= hal::Duration{0}) return error(hal::ErrorCode::invalid_argument, "stale_after must be positive");
  sensor_.reset();
  if (auto attached = attach(); !attached) return attached.error();
  rejected_ = {};
  accepted_ = 0;
  missed_ = 0;
  reopens_ = 0;
  lost_ = false;
  newest_.reset();
  return hal::ConfigureReport::valid();
}

hal::Result<void> HidCompass::on_start() {
  // Reports that queued up while stopped are old: their stamps would be wrong.
  for (int i = 0; handle_ && i < kMaxReportsPerRead && handle_->read(report_) > 0; ++i) {
  }
  newest_.reset();
  last_sequence_.reset();
  started_ = clock_.now();
  return hal::ok();
}

hal::Result<void> HidCompass::on_stop() { return hal::ok(); }

std::optional<hid::Reading> HidCompass::decode(std::span<const std::uint8_t> report, hid::RejectReason* why) const {
  if (config_.layout == HidCompassLayout::hid_sensor) return hid::decode_sensor(report, *sensor_, why);
  return hid::decode_touchline(report, config_.touchline, why);
}

hal::Result<void> HidCompass::try_reopen(hal::Timestamp now) {
  if (now < next_reopen_) {
    return hal::Error::format(hal::ErrorCode::disconnected, name(), "HID device %s lost; next reopen in %.0f ms",
                              selector_text_.c_str(), milliseconds(next_reopen_ - now));
  }
  next_reopen_ = now + config_.reopen_interval;
  // The device may come back at another /dev/hidrawN: find it again by its selector.
  // (Set-up work, allocating; the steady path does not come here.)
  if (auto attached = attach(); !attached) return attached.error();
  lost_ = false;
  last_sequence_.reset();
  ++reopens_;
  return hal::ok();
}

hal::Result<void> HidCompass::drain() {
  for (int i = 0; i < kMaxReportsPerRead; ++i) {
    const int got = handle_->read(report_);
    if (got == 0) return hal::ok();
    if (got < 0) {
      lost_ = true;
      next_reopen_ = clock_.now() + config_.reopen_interval;
      const std::string_view why = handle_->last_error();
      return hal::Error::format(hal::ErrorCode::disconnected, name(), "HID device %s (%s) disconnected: %.*s",
                                selector_text_.c_str(), path_.c_str(), static_cast<int>(why.size()),
                                why.data());
    }
    const auto report = std::span<const std::uint8_t>(report_).first(static_cast<std::size_t>(got));
    hid::RejectReason why{};
    const auto reading = decode(report, &why);
    if (!reading) {
      rejected_.count(why);
      last_reject_ = why;
      continue;
    }
    ++accepted_;
    if (reading->sequence) {
      if (last_sequence_) missed_ += static_cast<std::uint8_t>(*reading->sequence - *last_sequence_ - 1);
      last_sequence_ = reading->sequence;
    }
    // Stamped on arrival: the reports carry no time of their own.
    const double variance = config_.noise_std_rad * config_.noise_std_rad * reading->variance_scale;
    newest_ = hal::CompassSample{field_heading(*reading, config_), variance, clock_.now()};
  }
  return hal::ok();
}

hal::Result<hal::CompassSample> HidCompass::read() {
  if (auto active = require_active(); !active) return active.error();
  using Sample = hal::Result<hal::CompassSample>;
  if (lost_) {
    if (auto reopened = try_reopen(clock_.now()); !reopened) return track(Sample(reopened.error()));
  }
  if (auto drained = drain(); !drained) return track(Sample(drained.error()));
  const hal::Timestamp now = clock_.now();
  if (!newest_) {
    const std::string_view last = last_reject_ ? hid::to_string(*last_reject_) : std::string_view("none");
    return track(Sample(hal::Error::format(
        hal::ErrorCode::timeout, name(), "no heading from %s in %.0f ms (%llu reports rejected, last %.*s)",
        path_.c_str(), milliseconds(now - started_), static_cast<unsigned long long>(rejected_.errors()),
        static_cast<int>(last.size()), last.data())));
  }
  if (now - newest_->stamp > config_.stale_after) {
    return track(Sample(hal::Error::format(hal::ErrorCode::timeout, name(), "no heading for %.0f ms",
                                           milliseconds(now - newest_->stamp))));
  }
  return track(Sample(*newest_));
}

}  // namespace touchline::drivers
