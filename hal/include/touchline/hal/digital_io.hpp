#pragma once
// Digital inputs (IR ball sensors, bumpers) and outputs (roller motor, kicker, LED).
// Levels are logical: `active` is true when the sensor sees the ball or the output is on,
// whatever the wiring's polarity (the backend applies active-low).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "touchline/hal/device.hpp"
#include "touchline/hal/time.hpp"

namespace touchline::hal {

struct DigitalSample {
  bool active = false;
  Timestamp stamp;
};

struct DigitalEdge {
  std::uint32_t channel = 0;  // index into the device's channels
  bool active = false;        // the level after the edge
  Timestamp stamp;            // when the edge happened (the kernel's time, for GPIO)
};

// A bank of named input lines, read together (the Ball Blaster's two ball detectors).
class DigitalInputs : public Device {
 public:
  using Device::Device;
  DeviceKind kind() const final { return DeviceKind::digital_inputs; }

  virtual std::size_t channel_count() const = 0;
  virtual std::string_view channel_name(std::size_t channel) const = 0;
  virtual Result<DigitalSample> read(std::size_t channel) = 0;
  // Moves the edges seen since the last call, oldest first, into `out`; returns how many.
  // Edges that do not fit stay queued for the next call.
  virtual Result<std::size_t> read_edges(std::span<DigitalEdge> out) = 0;
};

class DigitalOutput : public Device {
 public:
  using Device::Device;
  DeviceKind kind() const final { return DeviceKind::digital_output; }

  virtual Result<void> write(bool active) = 0;
  virtual bool commanded() const = 0;
};

}  // namespace touchline::hal
