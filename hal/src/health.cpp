#include "touchline/hal/health.hpp"

namespace touchline::hal {

void HealthTracker::record_success() {
  ++health_.counters.operations;
  health_.counters.consecutive_errors = 0;
  ++good_streak_;
  if (health_.state != HealthState::ok && good_streak_ >= policy_.recover_after) {
    health_.state = HealthState::ok;
  }
}

void HealthTracker::record_error(const Error& error) {
  ++health_.counters.operations;
  ++health_.counters.errors;
  if (error.code() == ErrorCode::timeout) ++health_.counters.timeouts;
  ++health_.counters.consecutive_errors;
  good_streak_ = 0;
  health_.last_error = error;
  const bool fatal = error.code() == ErrorCode::disconnected || error.code() == ErrorCode::device_fault;
  if (fatal || health_.counters.consecutive_errors >= policy_.fail_after) {
    health_.state = HealthState::failed;
  } else if (health_.state == HealthState::ok) {
    health_.state = HealthState::degraded;
  }
}

void HealthTracker::reset_state() {
  health_.state = HealthState::ok;
  health_.counters.consecutive_errors = 0;
  good_streak_ = 0;
}

}  // namespace touchline::hal
