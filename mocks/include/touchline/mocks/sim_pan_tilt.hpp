#pragma once
// A simulated pan/tilt head: each axis slews toward its goal at the commanded speed
// (or the head's maximum), as a Dynamixel in joint mode does.

#include "touchline/hal/clock.hpp"
#include "touchline/hal/pan_tilt.hpp"

namespace touchline::mocks {

class SimPanTilt final : public hal::PanTiltHead {
 public:
  SimPanTilt(std::string name, const hal::Clock& clock, hal::PanTiltLimits limits)
      : PanTiltHead(std::move(name)), clock_(clock), limits_(limits) {}

  hal::PanTiltLimits limits() const override { return limits_; }
  hal::Result<void> command(const hal::PanTiltCommand& goal) override;
  hal::Result<hal::PanTiltState> read_state(hal::Duration timeout) override;

 private:
  hal::Result<hal::ConfigureReport> on_configure() override;
  hal::Result<void> on_start() override;
  hal::Result<void> on_stop() override { return hal::ok(); }
  void advance(hal::Timestamp now);

  const hal::Clock& clock_;
  hal::PanTiltLimits limits_;
  hal::PanTiltState state_;
  double speed_ = 0.0;
};

}  // namespace touchline::mocks
