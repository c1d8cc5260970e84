#pragma once
// A fault that lasts from `at_s` for `for_s` seconds after the world's start (negative
// `at_s`: never), as configured in a board's sim backend keys (fault_*_at_s, _for_s).
//
// With `every_s` > 0 (fault_*_every_s) it comes again and again, once in each period of
// `every_s` from `at_s` on, at a time within the period drawn from `seed` (uniform over the
// part of the period where it fits whole): a soak's faults at random times that are the
// same on every run of the same seed. Whether it is active is a function of the time alone:
// no state, nothing allocated, the same answer on any thread.

#include <cmath>
#include <cstdint>
#include <string_view>

#include "touchline/hal/time.hpp"

namespace touchline::mocks {

struct FaultWindow {
  double at_s = -1.0;
  double for_s = 0.0;
  double every_s = 0.0;    // 0: once
  std::uint64_t seed = 0;  // the periods' draws

  bool enabled() const { return at_s >= 0.0; }
  bool repeats() const { return every_s > 0.0 && every_s > for_s; }

  // When occurrence n (from 0) starts, in seconds after the world's start.
  double start_of(std::uint64_t n) const {
    if (!repeats()) return at_s;
    return at_s + static_cast<double>(n) * every_s + unit(n) * (every_s - for_s);
  }
  // How many occurrences have started by `t_s`.
  std::uint64_t started_by(double t_s) const {
    if (!enabled() || t_s < at_s) return 0;
    if (!repeats()) return 1;
    const auto n = static_cast<std::uint64_t>(std::floor((t_s - at_s) / every_s));
    return n + (t_s >= start_of(n) ? 1 : 0);
  }
  bool active_at(double t_s) const {
    if (!enabled() || t_s < at_s) return false;
    if (!repeats()) return t_s < at_s + for_s;
    const auto n = static_cast<std::uint64_t>(std::floor((t_s - at_s) / every_s));
    const double from = start_of(n);
    return t_s >= from && t_s < from + for_s;
  }
  bool active(hal::Timestamp now, hal::Timestamp start) const { return active_at(hal::to_seconds(now - start)); }

 private:
  // Occurrence n's draw in [0, 1): splitmix64 of the seed and n.
  double unit(std::uint64_t n) const {
    std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (n + 1);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  }
};

// The draws' seed of fault `fault` ("stall") of the device `role` in a run of `run_seed`:
// FNV-1a of "role/fault", mixed with the run's seed, so that each fault of each device has
// its own times, and a soak can say beforehand when each comes.
inline std::uint64_t fault_seed(std::uint64_t run_seed, std::string_view role, std::string_view fault) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  const auto mix = [&h](std::string_view s) {
    for (const char c : s) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ULL;
  };
  mix(role);
  mix("/");
  mix(fault);
  return h ^ (run_seed * 0x9e3779b97f4a7c15ULL);
}

}  // namespace touchline::mocks
