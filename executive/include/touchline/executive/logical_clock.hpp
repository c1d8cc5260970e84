#pragma once
// The clock that simulated devices read: the release time of the rate group that is
// running on the calling thread, not the wall clock. A device read from a slow group in
// its own thread then sees the same time in real-time mode as in virtual time, which is
// what makes a real-time run's trace equal to the virtual run's.
//
// Outside any release (set-up, shut-down) it reads the underlying clock.

#include "touchline/hal/clock.hpp"

namespace touchline::executive {

class LogicalClock final : public hal::Clock {
 public:
  explicit LogicalClock(hal::Clock& base) : base_(base) {}
  hal::Timestamp now() const override;
  void sleep_until(hal::Timestamp deadline) override { base_.sleep_until(deadline); }
  bool is_virtual() const override { return base_.is_virtual(); }

  // Set by the executive around each release on the thread that runs it.
  static void enter_release(hal::Timestamp release);
  static void leave_release();

 private:
  hal::Clock& base_;
};

// Code outside the schedule (device start-up) that must read a given logical time.
class LogicalTimeScope {
 public:
  explicit LogicalTimeScope(hal::Timestamp t) { LogicalClock::enter_release(t); }
  ~LogicalTimeScope() { LogicalClock::leave_release(); }
  LogicalTimeScope(const LogicalTimeScope&) = delete;
  LogicalTimeScope& operator=(const LogicalTimeScope&) = delete;
};

}  // namespace touchline::executive
