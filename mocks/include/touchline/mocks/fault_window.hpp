#pragma once
// A fault that lasts from `at_s` for `for_s` seconds after the world's start (negative
// `at_s`: never), as configured in a board's sim backend keys (fault_*_at_s, _for_s).

#include "touchline/hal/time.hpp"

namespace touchline::mocks {

struct FaultWindow {
  double at_s = -1.0;
  double for_s = 0.0;

  bool enabled() const { return at_s >= 0.0; }
  bool active(hal::Timestamp now, hal::Timestamp start) const {
    if (at_s < 0.0) return false;
    const double t = hal::to_seconds(now - start);
    return t >= at_s && t < at_s + for_s;
  }
};

}  // namespace touchline::mocks
