#include "touchline/drivers/quadrature.hpp"

#include <algorithm>

namespace touchline::drivers {

namespace {
// Gray-code order of the states when A leads B (forward): 00 -> 10 -> 11 -> 01 -> 00.
// kStep[from][to] is +1 forward, -1 backward, 0 for no change or an impossible jump.
constexpr int kStep[4][4] = {
    //  to 00  01  10  11
    {0, -1, +1, 0},  // from 00
    {+1, 0, 0, -1},  // from 01
    {-1, 0, 0, +1},  // from 10
    {0, +1, -1, 0},  // from 11
};
}  // namespace

void QuadratureDecoder::reset(bool a, bool b) { state_ = (a ? 2u : 0u) | (b ? 1u : 0u); }

void QuadratureDecoder::edge(QuadratureChannel channel, bool level) {
  const unsigned bit = channel == QuadratureChannel::a ? 2u : 1u;
  const unsigned next = level ? (state_ | bit) : (state_ & ~bit);
  if (next == state_) {
    // The line says it is where it was: an opposite edge between went unreported. The
    // two lost edges cancel in the count, but say the rate is too high.
    missed_ += 2;
    return;
  }
  count_ += kStep[state_][next];
  state_ = next;
}

std::size_t QuadratureMerger::add(QuadratureChannel channel, std::span<const GpioEvent> edges) {
  Queue& q = channel == QuadratureChannel::a ? a_ : b_;
  const std::size_t fit = std::min(edges.size(), q.events.size() - q.size);
  for (std::size_t i = 0; i < fit; ++i) q.events[q.size++] = edges[i];
  return edges.size() - fit;
}

std::size_t QuadratureMerger::decode_until(hal::Timestamp horizon, QuadratureDecoder& decoder) {
  std::size_t ia = 0, ib = 0;
  while (true) {
    const bool has_a = ia < a_.size && a_.events[ia].stamp <= horizon;
    const bool has_b = ib < b_.size && b_.events[ib].stamp <= horizon;
    if (!has_a && !has_b) break;
    if (has_a && (!has_b || a_.events[ia].stamp <= b_.events[ib].stamp)) {
      decoder.edge(QuadratureChannel::a, a_.events[ia++].active);
    } else {
      decoder.edge(QuadratureChannel::b, b_.events[ib++].active);
    }
  }
  auto drop = [](Queue& q, std::size_t n) {
    for (std::size_t i = n; i < q.size; ++i) q.events[i - n] = q.events[i];
    q.size -= n;
  };
  drop(a_, ia);
  drop(b_, ib);
  return ia + ib;
}

}  // namespace touchline::drivers
