#pragma once
// A range sensor (the Ball Blaster's sonar).

#include "touchline/hal/device.hpp"
#include "touchline/hal/time.hpp"

namespace touchline::hal {

struct RangeLimits {
  double min_m = 0.0;
  double max_m = 0.0;
  double field_of_view_rad = 0.0;
};

struct RangeSample {
  double distance_m = 0.0;
  // false: no echo between min_m and max_m; distance_m is then max_m when there is none,
  // min_m when something is nearer than min_m.
  bool valid = false;
  Timestamp stamp;
};

class RangeSensor : public Device {
 public:
  using Device::Device;
  DeviceKind kind() const final { return DeviceKind::range_sensor; }

  virtual RangeLimits limits() const = 0;
  virtual Result<RangeSample> read() = 0;
};

}  // namespace touchline::hal
