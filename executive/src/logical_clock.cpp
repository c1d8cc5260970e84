#include "touchline/executive/logical_clock.hpp"

namespace touchline::executive {

namespace {
struct ReleaseOnThisThread {
  bool active = false;
  hal::Timestamp time;
};
thread_local ReleaseOnThisThread current;
}  // namespace

hal::Timestamp LogicalClock::now() const { return current.active ? current.time : base_.now(); }

void LogicalClock::enter_release(hal::Timestamp release) { current = {true, release}; }
void LogicalClock::leave_release() { current.active = false; }

}  // namespace touchline::executive
