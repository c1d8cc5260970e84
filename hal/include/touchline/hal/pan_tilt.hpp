#pragma once
// A pan/tilt camera head (two Dynamixel servos on the AVBSLS and SAURO robots).
// Angles in radians, zero looking straight ahead and level; pan positive to the left,
// tilt positive up.

#include "touchline/hal/device.hpp"
#include "touchline/hal/time.hpp"

namespace touchline::hal {

struct PanTiltLimits {
  double pan_min_rad = 0.0;
  double pan_max_rad = 0.0;
  double tilt_min_rad = 0.0;
  double tilt_max_rad = 0.0;
  double max_speed_rad_s = 0.0;
};

struct PanTiltCommand {
  double pan_rad = 0.0;
  double tilt_rad = 0.0;
  double speed_rad_s = 0.0;  // 0 means the head's maximum speed
};

struct PanTiltState {
  double pan_rad = 0.0;            // measured
  double tilt_rad = 0.0;
  double commanded_pan_rad = 0.0;  // the goal in force
  double commanded_tilt_rad = 0.0;
  double speed_rad_s = 0.0;        // measured speed of the faster axis
  bool moving = false;
  Timestamp stamp;                 // when the position was read
};

class PanTiltHead : public Device {
 public:
  using Device::Device;
  DeviceKind kind() const final { return DeviceKind::pan_tilt; }

  virtual PanTiltLimits limits() const = 0;
  // A goal outside the limits is ErrorCode::invalid_argument, not clamped silently.
  virtual Result<void> command(const PanTiltCommand& goal) = 0;
  virtual Result<PanTiltState> read_state(Duration timeout) = 0;
};

}  // namespace touchline::hal
