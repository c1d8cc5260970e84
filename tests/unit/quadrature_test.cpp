// x4 quadrature decoding from the two lines' edges, and what a lost edge does.

#include <gtest/gtest.h>

#include <array>
#include <vector>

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

namespace {
touchline::drivers::GpioEvent at(bool level, double ms) {
  return {level, touchline::hal::Timestamp::from_ns(static_cast<std::int64_t>(ms * 1e6))};
}
}  // namespace

TEST(QuadratureMerger, PutsTheTwoLinesEdgesInTimeOrder) {
  // Forward: A rises at 1 ms, B at 2, A falls at 3, B at 4. Read line by line, A's edges
  // all come first: decoded in that order they would count +1 -1 ... wrongly.
  touchline::drivers::QuadratureMerger m;
  QuadratureDecoder d;
  d.reset(false, false);
  const std::array a{at(true, 1), at(false, 3)};
  const std::array b{at(true, 2), at(false, 4)};
  EXPECT_EQ(m.add(QuadratureChannel::a, a), 0u);
  EXPECT_EQ(m.add(QuadratureChannel::b, b), 0u);
  EXPECT_EQ(m.decode_until(touchline::hal::Timestamp::from_ns(10'000'000), d), 4u);
  EXPECT_EQ(d.count(), 4);
  EXPECT_EQ(d.missed(), 0u);
}

TEST(QuadratureMerger, KeepsEdgesPastTheHorizonForTheNextCall) {
  touchline::drivers::QuadratureMerger m;
  QuadratureDecoder d;
  d.reset(false, false);
  const std::array a1{at(true, 1), at(false, 3)};
  m.add(QuadratureChannel::a, a1);
  // B's edge at 2 ms is queued late: the first drain at 2.5 ms sees only A's rise (the
  // horizon), so A's fall at 3 waits...
  EXPECT_EQ(m.decode_until(touchline::hal::Timestamp::from_ns(2'500'000), d), 1u);
  EXPECT_EQ(m.waiting(), 1u);
  // ... and B's edge, read on the next wake-up, still goes before it.
  const std::array b{at(true, 2), at(false, 4)};
  m.add(QuadratureChannel::b, b);
  EXPECT_EQ(m.decode_until(touchline::hal::Timestamp::from_ns(5'000'000), d), 3u);
  EXPECT_EQ(d.count(), 4);
  EXPECT_EQ(d.missed(), 0u);
}

TEST(QuadratureMerger, AFullQueueSaysHowManyItLost) {
  touchline::drivers::QuadratureMerger m;
  std::vector<touchline::drivers::GpioEvent> many;
  for (std::size_t i = 0; i < touchline::drivers::QuadratureMerger::kCapacity + 5; ++i) many.push_back(at(i % 2 == 0, static_cast<double>(i)));
  EXPECT_EQ(m.add(QuadratureChannel::a, many), 5u);
  EXPECT_EQ(m.waiting(), touchline::drivers::QuadratureMerger::kCapacity);
}
