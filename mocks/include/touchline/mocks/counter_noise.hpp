#pragma once
// Noise keyed by what it belongs to (a device's seed and the index of the sample), not by
// how many draws came before: the same sample gets the same noise however often, or how
// rarely, the device is read.

#include <cmath>
#include <cstdint>
#include <numbers>

namespace touchline::mocks {

// A well-mixed 64-bit value of (seed, index): splitmix64's finaliser.
inline std::uint64_t counter_hash(std::uint64_t seed, std::uint64_t index) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (index + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Uniform in (0, 1).
inline double counter_uniform(std::uint64_t seed, std::uint64_t index) {
  return (static_cast<double>(counter_hash(seed, index) >> 11) + 0.5) * 0x1.0p-53;
}

// Standard normal (Box-Muller over two keyed uniforms).
inline double counter_normal(std::uint64_t seed, std::uint64_t index) {
  const double u1 = counter_uniform(seed, 2 * index);
  const double u2 = counter_uniform(seed, 2 * index + 1);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace touchline::mocks
