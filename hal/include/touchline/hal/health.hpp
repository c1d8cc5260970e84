#pragma once
// Per-device health: ok / degraded / failed, the last error, and counters. A device
// keeps one HealthTracker and reports every operation to it; the tracker decides the
// state, so that every backend degrades and recovers by the same rule:
//   - an error of code disconnected or device_fault fails the device at once;
//   - any other error degrades it, and `fail_after` errors in a row fail it;
//   - `recover_after` good operations in a row bring it back to ok.

#include <cstdint>
#include <optional>
#include <string_view>

#include "touchline/hal/error.hpp"

namespace touchline::hal {

enum class HealthState : unsigned char { ok, degraded, failed };
std::string_view to_string(HealthState state);

struct HealthCounters {
  std::uint64_t operations = 0;  // calls that did I/O, good or bad
  std::uint64_t errors = 0;      // calls that returned an error (timeouts included)
  std::uint64_t timeouts = 0;    // of the errors, how many were timeouts
  std::uint32_t consecutive_errors = 0;
};

struct DeviceHealth {
  HealthState state = HealthState::ok;
  HealthCounters counters;
  std::optional<Error> last_error;
};

struct HealthPolicy {
  std::uint32_t fail_after = 5;
  std::uint32_t recover_after = 10;
};

class HealthTracker {
 public:
  explicit HealthTracker(HealthPolicy policy = {}) : policy_(policy) {}

  void record_success();
  void record_error(const Error& error);
  // The device was stopped or reconfigured by hand: forget the error streak.
  void reset_state();

  const DeviceHealth& health() const { return health_; }

 private:
  HealthPolicy policy_;
  DeviceHealth health_;
  std::uint32_t good_streak_ = 0;
};

}  // namespace touchline::hal
