#include "touchline/executive/stop_request.hpp"

#include <time.h>

namespace touchline::executive {

std::int64_t StopRequest::monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void StopRequest::request(int cause) noexcept {
  // The cause first, so that whoever sees the time sees its cause (release/acquire).
  std::int64_t none = 0;
  const std::int64_t now = monotonic_ns();
  int no_cause = 0;
  cause_.compare_exchange_strong(no_cause, cause, std::memory_order_acq_rel);
  at_ns_.compare_exchange_strong(none, now > 0 ? now : 1, std::memory_order_acq_rel);
}

}  // namespace touchline::executive
