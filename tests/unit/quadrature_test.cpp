// x4 quadrature decoding from the two lines' edges, and what a lost edge does.

#include <gtest/gtest.h>

#include "touchline/drivers/quadrature.hpp"

using touchline::drivers::QuadratureChannel;
using touchline::drivers::QuadratureDecoder;

namespace {
// One full cycle forward (A leads B): A rises, B rises, A falls, B falls.
void forward_cycle(QuadratureDecoder& d) {
  d.edge(QuadratureChannel::a, true);
  d.edge(QuadratureChannel::b, true);
  d.edge(QuadratureChannel::a, false);
  d.edge(QuadratureChannel::b, false);
}
void backward_cycle(QuadratureDecoder& d) {
  d.edge(QuadratureChannel::b, true);
  d.edge(QuadratureChannel::a, true);
  d.edge(QuadratureChannel::b, false);
  d.edge(QuadratureChannel::a, false);
}
}  // namespace

TEST(Quadrature, EveryEdgeIsOneCountForwardWhenALeads) {
  QuadratureDecoder d;
  d.reset(false, false);
  d.edge(QuadratureChannel::a, true);
  EXPECT_EQ(d.count(), 1);
  d.edge(QuadratureChannel::b, true);
  EXPECT_EQ(d.count(), 2);
  d.edge(QuadratureChannel::a, false);
  d.edge(QuadratureChannel::b, false);
  EXPECT_EQ(d.count(), 4);
  for (int i = 0; i < 10; ++i) forward_cycle(d);
  EXPECT_EQ(d.count(), 44);
  EXPECT_EQ(d.missed(), 0u);
}

TEST(Quadrature, BackwardCountsDownAndAReversalMidCycleCountsExactly) {
  QuadratureDecoder d;
  d.reset(false, false);
  for (int i = 0; i < 3; ++i) backward_cycle(d);
  EXPECT_EQ(d.count(), -12);
  // Forward two edges, then back over the same two: the wheel rocked, net zero.
  d.edge(QuadratureChannel::a, true);
  d.edge(QuadratureChannel::b, true);
  d.edge(QuadratureChannel::b, false);
  d.edge(QuadratureChannel::a, false);
  EXPECT_EQ(d.count(), -12);
  EXPECT_EQ(d.missed(), 0u);
}

TEST(Quadrature, StartsFromTheLevelsItIsGiven) {
  QuadratureDecoder d;
  d.reset(true, true);  // the wheel stopped in state 11
  d.edge(QuadratureChannel::a, false);  // 11 -> 01 is forward
  EXPECT_EQ(d.count(), 1);
  EXPECT_FALSE(d.a());
  EXPECT_TRUE(d.b());
}

TEST(Quadrature, ALineReportedAtItsOwnLevelIsAMissNotACount) {
  QuadratureDecoder d;
  d.reset(false, false);
  d.edge(QuadratureChannel::a, true);
  d.edge(QuadratureChannel::a, true);  // its fall (and this rise) : the fall was lost
  EXPECT_EQ(d.count(), 1);
  EXPECT_EQ(d.missed(), 2u);
}
