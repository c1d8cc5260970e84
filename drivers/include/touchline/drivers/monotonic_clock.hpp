#pragma once
// The real clock: CLOCK_MONOTONIC, and clock_nanosleep to an absolute deadline, so a
// late wake-up is never carried into the next period.

#include "touchline/hal/clock.hpp"

namespace touchline::drivers {

class MonotonicClock final : public hal::Clock {
 public:
  hal::Timestamp now() const override;
  void sleep_until(hal::Timestamp deadline) override;
  bool is_virtual() const override { return false; }
};

}  // namespace touchline::drivers
