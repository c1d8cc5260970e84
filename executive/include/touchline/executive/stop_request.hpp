#pragma once
// A request from outside the schedule to end the run early and safely: a signal handler's
// (SIGTERM from systemd, SIGINT from a terminal). The handler only calls request(), which
// stores the time and the cause in lock-free atomics and reads CLOCK_MONOTONIC, all
// async-signal-safe; the executive looks at it before every tick and, when it is set,
// runs the safe-stop hook (wheels to zero, servos hold) and returns from run_ticks().

#include <atomic>
#include <cstdint>

namespace touchline::executive {

class StopRequest {
 public:
  // Async-signal-safe. `cause` is what the caller wants to see again (a signal number);
  // a second request keeps the first one's time and cause.
  void request(int cause) noexcept;
  bool requested() const noexcept { return at_ns_.load(std::memory_order_acquire) != 0; }
  // CLOCK_MONOTONIC of the first request, in nanoseconds; 0 when none came.
  std::int64_t requested_at_ns() const noexcept { return at_ns_.load(std::memory_order_acquire); }
  int cause() const noexcept { return cause_.load(std::memory_order_acquire); }

  // CLOCK_MONOTONIC now, in nanoseconds (async-signal-safe: clock_gettime).
  static std::int64_t monotonic_ns() noexcept;

 private:
  static_assert(std::atomic<std::int64_t>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
                "a signal handler may only touch lock-free atomics");
  std::atomic<std::int64_t> at_ns_{0};
  std::atomic<int> cause_{0};
};

}  // namespace touchline::executive
