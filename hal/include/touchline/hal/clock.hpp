#pragma once
// A clock the executive schedules on and every device stamps its samples with. The real
// one (drivers/clock) is CLOCK_MONOTONIC; the virtual one (executive/) jumps to the
// time asked for, so a schedule runs as fast as the CPU allows and replays exactly.

#include "touchline/hal/time.hpp"

namespace touchline::hal {

class Clock {
 public:
  virtual ~Clock() = default;
  virtual Timestamp now() const = 0;
  // Returns at `deadline` or later (never earlier). Absolute, so that a late wake-up is
  // not carried into the next period.
  virtual void sleep_until(Timestamp deadline) = 0;
  virtual bool is_virtual() const = 0;
};

}  // namespace touchline::hal
