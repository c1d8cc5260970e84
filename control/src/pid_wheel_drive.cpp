#include "touchline/control/pid_wheel_drive.hpp"

#include <cmath>
#include <stdexcept>

namespace touchline::control {

PidWheelDrive::PidWheelDrive(std::string name, const hal::Clock& clock, hal::WheelGeometry geometry,
                             WheelControllerConfig wheel_config, std::vector<PidWheel> wheels)
    : WheelDrive(std::move(name)), clock_(clock), geometry_(geometry), wheels_(std::move(wheels)) {
  if (wheels_.size() != geometry_.wheel_count || wheels_.size() > hal::kMaxWheels) {
    throw std::invalid_argument("pid wheel drive: " + std::to_string(wheels_.size()) + " wheels for a geometry of " +
                                std::to_string(geometry_.wheel_count));
  }
  wheel_config.counts_per_rev = geometry_.counts_per_revolution;
  for (auto& w : wheels_) {
    if (!w.motor || !w.encoder) throw std::invalid_argument("pid wheel drive: wheel " + w.name + " lacks a motor or encoder");
    controllers_.push_back(std::make_unique<WheelController>(wheel_config, *w.motor, *w.encoder));
  }
}

PidWheelDrive::~PidWheelDrive() { close_all(); }

void PidWheelDrive::close_all() {
  if (!open_) return;
  for (auto& c : controllers_) (void)c->stop();
  for (auto& w : wheels_) {
    w.motor->close();
    w.encoder->close();
  }
  open_ = false;
}

void PidWheelDrive::stop_all() {
  for (auto& c : controllers_) {
    c->set_target(0.0);
    (void)c->stop();
  }
}

hal::Result<hal::ConfigureReport> PidWheelDrive::on_configure() {
  close_all();  // configure() may follow stop(): open afresh
  for (auto& w : wheels_) {
    hal::Result<void> r = w.motor->open();
    if (r) r = w.encoder->open();
    if (!r) {
      for (auto& o : wheels_) {
        o.motor->close();
        o.encoder->close();
      }
      return wheel_error(w, r.error());
    }
  }
  open_ = true;
  return hal::ConfigureReport::valid();
}

hal::Error PidWheelDrive::wheel_error(const PidWheel& w, const hal::Error& e) const {
  return hal::Error::format(e.code(), name(), "wheel %s: %.*s", w.name.c_str(), static_cast<int>(e.message().size()),
                            e.message().data());
}

hal::Result<void> PidWheelDrive::on_start() {
  for (std::size_t i = 0; i < wheels_.size(); ++i) {
    auto c = wheels_[i].encoder->count();
    if (!c) return wheel_error(wheels_[i], c.error());
    zero_[i] = *c;  // counts start at zero at start()
    controllers_[i]->set_target(0.0);
    controllers_[i]->reset();
  }
  return hal::Result<void>();
}

hal::Result<void> PidWheelDrive::on_stop() {
  stop_all();
  return hal::Result<void>();
}

hal::Result<void> PidWheelDrive::set_wheel_speeds(const hal::WheelSpeeds& speeds) {
  if (auto active = require_active(); !active) return active;
  for (std::size_t i = 0; i < wheels_.size(); ++i) {
    if (!(std::abs(speeds.rad_s[i]) <= geometry_.max_wheel_speed_rad_s)) {
      return track(hal::Result<void>(hal::Error::format(hal::ErrorCode::invalid_argument, name(),
          "wheel %s speed %.3f rad/s beyond the limit of %.3f rad/s", wheels_[i].name.c_str(), speeds.rad_s[i],
          geometry_.max_wheel_speed_rad_s)));
    }
  }
  for (std::size_t i = 0; i < wheels_.size(); ++i) controllers_[i]->set_target(speeds.rad_s[i]);
  return track(hal::Result<void>());
}

hal::Result<hal::EncoderSample> PidWheelDrive::read_encoders() {
  if (auto active = require_active(); !active) return active.error();
  hal::EncoderSample sample;
  sample.stamp = clock_.now();
  for (std::size_t i = 0; i < wheels_.size(); ++i) {
    auto c = wheels_[i].encoder->count();
    if (!c) {
      stop_all();
      return track(hal::Result<hal::EncoderSample>(wheel_error(wheels_[i], c.error())));
    }
    sample.counts[i] = *c - zero_[i];
  }
  return track(hal::Result<hal::EncoderSample>(sample));
}

hal::Result<void> PidWheelDrive::run_loops(hal::Timestamp now) {
  if (auto active = require_active(); !active) return active;
  for (std::size_t i = 0; i < wheels_.size(); ++i) {
    if (auto r = controllers_[i]->update(now); !r) {
      stop_all();
      return track(hal::Result<void>(wheel_error(wheels_[i], r.error())));
    }
  }
  return track(hal::Result<void>());
}

}  // namespace touchline::control
