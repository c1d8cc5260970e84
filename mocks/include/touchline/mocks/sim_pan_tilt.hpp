#pragma once
// A simulated pan/tilt head over the world's head: each axis slews toward its goal at the
// commanded speed (or the head's maximum), as a Dynamixel in joint mode does, and readings
// are quantised to the servo's resolution (0.29 degrees for an AX-12: 300 degrees over
// 1024 steps).

#include "touchline/hal/clock.hpp"
#include "touchline/hal/pan_tilt.hpp"
#include "touchline/mocks/fault_window.hpp"
#include "touchline/mocks/sim_world.hpp"

namespace touchline::mocks {

class SimPanTilt final : public hal::PanTiltHead {
 public:
  SimPanTilt(std::string name, SimWorld& world, const hal::Clock& clock, hal::PanTiltLimits limits,
             double resolution_rad);

  hal::PanTiltLimits limits() const override { return limits_; }
  // A servo that stops answering (timeouts), and one that reports overload (a device fault,
  // the head stops where it is).
  void set_faults(FaultWindow silent, FaultWindow overload) {
    silent_ = silent;
    overload_ = overload;
  }
  hal::Result<void> command(const hal::PanTiltCommand& goal) override;
  hal::Result<hal::PanTiltState> read_state(hal::Duration timeout) override;

 private:
  hal::Result<hal::ConfigureReport> on_configure() override;
  hal::Result<void> on_start() override;
  hal::Result<void> on_stop() override { return hal::ok(); }
  double quantise(double rad) const;

  SimWorld& world_;
  const hal::Clock& clock_;
  hal::PanTiltLimits limits_;
  double resolution_rad_;
  hal::PanTiltState last_;
  double commanded_speed_ = 0.0;
  FaultWindow silent_;
  FaultWindow overload_;
  hal::Result<void> fault(hal::Timestamp now);
};

}  // namespace touchline::mocks
