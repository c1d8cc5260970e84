#pragma once
// The parts a software wheel-speed loop is made of (control::WheelController): a motor
// taking a duty and an incremental encoder. They are not devices of their own on a board:
// the `pid` drive backend owns one of each per wheel and runs them through its lifecycle.

#include <cstdint>
#include <string>

#include "touchline/hal/result.hpp"

namespace touchline::hal {

// A motor driven by a signed duty: -1 full reverse, 0 stop, +1 full forward (positive
// duty turns the wheel in its positive direction; the backend handles wiring polarity).
class MotorOutput {
 public:
  virtual ~MotorOutput() = default;
  virtual Result<void> open() = 0;   // claims the hardware, duty 0
  virtual void close() = 0;               // duty 0, releases the hardware
  virtual Result<void> set_duty(double duty) = 0;
  virtual std::string describe() const = 0;
};

// An incremental encoder: counts accumulated since open(), positive in the wheel's
// positive direction, never wrapping.
class WheelEncoder {
 public:
  virtual ~WheelEncoder() = default;
  virtual Result<void> open() = 0;
  virtual void close() = 0;
  virtual Result<std::int64_t> count() = 0;
  virtual std::string describe() const = 0;
};

}  // namespace touchline::hal
