#pragma once
// Quadrature decoding (x4): two encoder channels A and B, a quarter period apart; every
// edge of either is one count, forward when A leads B. The decoder takes the edges of the
// two lines as the kernel reports them (each line's own events, with their timestamps)
// and keeps the count; it does no I/O and allocates nothing.
//
// An edge the kernel did not deliver (its event queue overflowed, or two edges came
// closer than the GPIO controller resolves) shows later as a line reported at the level
// it already had. That edge and the lost one are counted in missed(), and the count may
// be off by up to two counts per miss (a lost edge can make the next one of the other
// line look like a step back). A growing missed() means the count rate is past what GPIO
// edge events carry on this machine (docs/wheel-control.md).

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "touchline/drivers/gpio.hpp"
#include "touchline/hal/time.hpp"

namespace touchline::drivers {

enum class QuadratureChannel : unsigned char { a, b };

class QuadratureDecoder {
 public:
  // Sets the lines' present levels (read once at start), without counting.
  void reset(bool a, bool b);
  // One edge of one line: its level after the edge.
  void edge(QuadratureChannel channel, bool level);

  std::int64_t count() const { return count_; }
  std::uint64_t missed() const { return missed_; }
  bool a() const { return (state_ & 2u) != 0; }
  bool b() const { return (state_ & 1u) != 0; }

 private:
  unsigned state_ = 0;  // (A << 1) | B
  std::int64_t count_ = 0;
  std::uint64_t missed_ = 0;
};

// Puts the edges of the two lines, each read from its own kernel queue, into one time
// order for the decoder. An edge stamped before the moment both queues were drained is in
// its queue by then, whichever line it is on, except for the short time between the
// kernel's stamp (in its interrupt handler) and its queueing (in the handler's thread):
// so decode_until() takes the edges stamped up to a horizon a guard before that moment
// and keeps the later ones for the next call. Fixed capacity, no allocation.
class QuadratureMerger {
 public:
  static constexpr std::size_t kCapacity = 128;  // per line; the kernel queues 16

  // Queues one line's edges, oldest first; returns how many did not fit (lost).
  std::size_t add(QuadratureChannel channel, std::span<const GpioEvent> edges);
  // Feeds `decoder` every queued edge stamped at or before `horizon`, oldest first;
  // returns how many.
  std::size_t decode_until(hal::Timestamp horizon, QuadratureDecoder& decoder);
  std::size_t waiting() const { return a_.size + b_.size; }

 private:
  struct Queue {
    std::array<GpioEvent, kCapacity> events{};
    std::size_t size = 0;
  };
  Queue a_, b_;
};

}  // namespace touchline::drivers
