#include "touchline/drivers/monotonic_clock.hpp"

#include <cerrno>
#include <ctime>

namespace touchline::drivers {

hal::Timestamp MonotonicClock::now() const {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return hal::Timestamp::from_ns(static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec);
}

void MonotonicClock::sleep_until(hal::Timestamp deadline) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline.ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(deadline.ns % 1'000'000'000);
  // A signal interrupts the sleep with EINTR; the deadline is absolute, so sleep again.
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace touchline::drivers
