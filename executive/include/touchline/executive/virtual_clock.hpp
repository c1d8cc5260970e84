#pragma once
// Virtual time: sleep_until() jumps to the deadline at once. Every mock device reads
// this clock, so a whole match runs as fast as the CPU allows and replays exactly.

#include "touchline/hal/clock.hpp"

namespace touchline::executive {

class VirtualClock final : public hal::Clock {
 public:
  explicit VirtualClock(hal::Timestamp start = {}) : now_(start) {}
  hal::Timestamp now() const override { return now_; }
  void sleep_until(hal::Timestamp deadline) override {
    if (deadline > now_) now_ = deadline;
  }
  bool is_virtual() const override { return true; }

 private:
  hal::Timestamp now_;
};

}  // namespace touchline::executive
