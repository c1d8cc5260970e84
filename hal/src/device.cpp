#include "touchline/hal/device.hpp"

namespace touchline::hal {

Result<ConfigureReport> Device::configure() {
  if (state_ == LifecycleState::active) {
    return error(ErrorCode::invalid_argument, "configure() while active: stop() first");
  }
  auto report = on_configure();
  if (!report.ok()) {
    health_.record_error(report.error());
    state_ = LifecycleState::unconfigured;
    return report;
  }
  health_.reset_state();
  state_ = LifecycleState::configured;
  return report;
}

Result<void> Device::start() {
  if (state_ == LifecycleState::active) return ok();
  if (state_ != LifecycleState::configured) {
    return error(ErrorCode::invalid_argument, "start() before configure()");
  }
  auto started = on_start();
  if (!started.ok()) {
    health_.record_error(started.error());
    return started;
  }
  state_ = LifecycleState::active;
  return ok();
}

Result<void> Device::stop() {
  if (state_ != LifecycleState::active) return ok();
  auto stopped = on_stop();
  // A device that failed to stop cleanly is still no longer running for us.
  state_ = LifecycleState::configured;
  if (!stopped.ok()) health_.record_error(stopped.error());
  return stopped;
}

Result<void> Device::require_active() const {
  if (state_ == LifecycleState::active) return ok();
  return error(ErrorCode::invalid_argument, "device is not started");
}

}  // namespace touchline::hal
