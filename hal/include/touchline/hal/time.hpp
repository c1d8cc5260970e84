#pragma once
// Time in touchline: integer nanoseconds of CLOCK_MONOTONIC (or of the virtual clock,
// which counts the same way from zero). Integer so that virtual time is exact and a
// replay is bit-for-bit; signed so that differences are ordinary arithmetic.

#include <chrono>
#include <compare>
#include <cstdint>

namespace touchline::hal {

using Duration = std::chrono::nanoseconds;

// A point in monotonic time (the virtual clock starts at zero).
struct Timestamp {
  std::int64_t ns = 0;

  static constexpr Timestamp from_ns(std::int64_t n) { return Timestamp{n}; }
  static constexpr Timestamp from_seconds(double s) {
    return Timestamp{static_cast<std::int64_t>(s * 1e9 + (s >= 0 ? 0.5 : -0.5))};  // nearest ns
  }
  constexpr double seconds() const { return static_cast<double>(ns) * 1e-9; }

  friend constexpr auto operator<=>(Timestamp, Timestamp) = default;
  friend constexpr Timestamp operator+(Timestamp t, Duration d) { return Timestamp{t.ns + d.count()}; }
  friend constexpr Timestamp operator-(Timestamp t, Duration d) { return Timestamp{t.ns - d.count()}; }
  friend constexpr Duration operator-(Timestamp a, Timestamp b) { return Duration{a.ns - b.ns}; }
  constexpr Timestamp& operator+=(Duration d) { ns += d.count(); return *this; }
};

constexpr double to_seconds(Duration d) { return static_cast<double>(d.count()) * 1e-9; }
constexpr Duration from_seconds(double s) {
  return Duration{static_cast<std::int64_t>(s * 1e9 + (s >= 0 ? 0.5 : -0.5))};  // nearest ns
}

}  // namespace touchline::hal
