#pragma once
// The trace hash: FNV-1a (64-bit) over what every task read and wrote, tick by tick.
// Two runs of the same board and seed in virtual time give the same hash; any change in
// the data flow (a value, a version, the order of tasks) gives another.

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <type_traits>

#include "touchline/hal/time.hpp"

namespace touchline::executive {

class TraceHasher {
 public:
  void add_bytes(const void* data, std::size_t size) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) {
      state_ ^= p[i];
      state_ *= kPrime;
    }
  }
  // Times are hashed relative to the epoch (the schedule's start): a run on the real clock
  // then hashes like the same run in virtual time, which starts at zero.
  void set_epoch(hal::Timestamp epoch) { epoch_ = epoch; }
  void add_time(hal::Timestamp t) {
    const std::int64_t relative = (t - epoch_).count();
    add_bytes(&relative, sizeof relative);
  }
  std::uint64_t value() const { return state_; }
  // 16 lower-case hex digits.
  std::string hex() const;

 private:
  static constexpr std::uint64_t kOffsetBasis = 0xcbf29ce484222325ULL;
  static constexpr std::uint64_t kPrime = 0x100000001b3ULL;
  std::uint64_t state_ = kOffsetBasis;
  hal::Timestamp epoch_;
};

// Arithmetic values by their exact bits; -0.0 and 0.0 differ, as they may in a filter.
template <class T>
  requires std::is_arithmetic_v<T> || std::is_enum_v<T>
void hash_append(TraceHasher& h, T v) {
  if constexpr (std::is_same_v<T, bool>) {
    const unsigned char b = v ? 1 : 0;
    h.add_bytes(&b, 1);
  } else if constexpr (std::is_floating_point_v<T>) {
    static_assert(sizeof(T) == 8 || sizeof(T) == 4);
    using Bits = std::conditional_t<sizeof(T) == 8, std::uint64_t, std::uint32_t>;
    const Bits bits = std::bit_cast<Bits>(v);
    h.add_bytes(&bits, sizeof bits);
  } else {
    h.add_bytes(&v, sizeof v);
  }
}

template <class T, std::size_t N>
void hash_append(TraceHasher& h, const std::array<T, N>& a) {
  for (const auto& x : a) hash_append(h, x);
}

inline void hash_append(TraceHasher& h, std::string_view s) { h.add_bytes(s.data(), s.size()); }

// A type can be carried by a channel when it can be copied without allocating and the
// trace can hash it.
template <class T>
concept ChannelValue = std::is_trivially_copyable_v<T> && std::is_default_constructible_v<T> &&
                       requires(TraceHasher& h, const T& v) { hash_append(h, v); };

}  // namespace touchline::executive
