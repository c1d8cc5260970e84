#include "touchline/drivers/quadrature.hpp"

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

}  // namespace touchline::drivers
