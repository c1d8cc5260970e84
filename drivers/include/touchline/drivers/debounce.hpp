#pragma once
// A software debounce for one digital line (issue #7: an IR ball detector or a bumper
// whose contact bounces): the raw edges the kernel timestamps go in, clean edges come
// out. The debounced level follows the raw level once the raw level has stayed the same
// for `hold`; a burst of raw edges that ends where it started (a glitch) gives no edge.
// The clean edge carries the time of the first raw edge of its burst, so debouncing
// delays when an edge is known, not when it happened.
//
// Allocation-free; the owner feeds raw edges in time order as it reads them, and asks
// for clean ones with the current time (a burst's hold may end between raw edges).

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "touchline/hal/time.hpp"

namespace touchline::drivers {

struct LineEdge {
  bool level = false;  // the level after the edge
  hal::Timestamp stamp;
};

class EdgeDebouncer {
 public:
  EdgeDebouncer(hal::Duration hold, bool initial_level) : hold_(hold), stable_(initial_level), raw_level_(initial_level) {}

  // A raw edge from the line: the level it went to, and when.
  void raw_edge(const LineEdge& edge);
  // The next clean edge that is certain by `now`, oldest first; nullopt when none is.
  std::optional<LineEdge> clean_edge(hal::Timestamp now);

  bool level() const { return stable_; }
  bool raw_level() const { return raw_level_; }  // the level of the last raw edge (or the initial one)
  std::uint64_t glitches() const { return glitches_; }  // bursts that ended where they began
  std::uint64_t lost() const { return lost_; }          // clean edges not asked for in time

 private:
  // Ends the current burst: an edge if the level changed, a glitch if not.
  void settle();

  static constexpr std::size_t kQueue = 8;
  hal::Duration hold_;
  bool stable_;
  bool raw_level_;
  bool in_burst_ = false;
  hal::Timestamp burst_start_;
  hal::Timestamp last_raw_;
  std::array<LineEdge, kQueue> queue_{};
  std::size_t head_ = 0, count_ = 0;
  std::uint64_t glitches_ = 0, lost_ = 0;
};

}  // namespace touchline::drivers
