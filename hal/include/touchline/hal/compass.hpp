#pragma once
// A heading sensor (KVH C100 on RS232 for SAURO, an IMU's magnetometer for ERSOW).
// The heading is in the field frame: counter-clockwise from the field's +x axis, in
// (-pi, pi]; the backend applies the board's offset from magnetic north.

#include "touchline/hal/device.hpp"
#include "touchline/hal/time.hpp"

namespace touchline::hal {

struct CompassSample {
  double heading_rad = 0.0;
  double variance_rad2 = 0.0;  // the backend's own estimate of its noise
  Timestamp stamp;
};

class Compass : public Device {
 public:
  using Device::Device;
  DeviceKind kind() const final { return DeviceKind::compass; }

  // The newest sample; the same sample twice (same stamp) when none is newer.
  virtual Result<CompassSample> read() = 0;
};

}  // namespace touchline::hal
