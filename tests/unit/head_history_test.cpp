// The head's angles at a frame's capture time: interpolated between the samples around
// it, refused where they would be a guess, and with no allocation.

#include <gtest/gtest.h>

#include <chrono>

#include "heap_counter.hpp"
#include "touchline/vision/head_history.hpp"

namespace vision = touchline::vision;
using touchline::hal::PanTiltState;
using touchline::hal::Timestamp;

namespace {
PanTiltState at_ms(double ms, double pan, double tilt = 0.0, bool moving = false) {
  PanTiltState s;
  s.moving = moving;
  s.pan_rad = pan;
  s.tilt_rad = tilt;
  s.stamp = Timestamp::from_seconds(ms / 1000.0);
  return s;
}
Timestamp ms(double m) { return Timestamp::from_seconds(m / 1000.0); }
}  // namespace

TEST(HeadHistory, InterpolatesBetweenTheSamplesAroundTheCaptureTime) {
  vision::HeadHistory h;
  // A head sweeping at 2 rad/s, read every 20 ms.
  for (int i = 0; i <= 10; ++i) h.record(at_ms(20.0 * i, 0.04 * i, -0.01 * i));
  const auto r = h.at(ms(135.0));  // between the samples at 120 and 140 ms
  ASSERT_EQ(r.outcome, vision::HeadLookup::ok);
  EXPECT_NEAR(r.angles.pan_rad, 0.27, 1e-12);
  EXPECT_NEAR(r.angles.tilt_rad, -0.0675, 1e-12);
  // Exactly on a sample, and the newest for a time just after it.
  EXPECT_NEAR(h.at(ms(60.0)).angles.pan_rad, 0.12, 1e-12);
  const auto after = h.at(ms(210.0));
  ASSERT_EQ(after.outcome, vision::HeadLookup::ok);
  EXPECT_NEAR(after.angles.pan_rad, 0.4, 1e-12);
  // The latest angles would have been 0.4 rad: 0.13 rad (7 degrees) off for the 135 ms frame.
}

// A frame exposed after the newest read the camera task can see, while the head still
// slews: the angles go on at the last two reads' speed; once the head says it stopped,
// they hold.
TEST(HeadHistory, ExtrapolatesAMovingHeadAtItsLastSpeed) {
  vision::HeadHistory h;
  for (int i = 0; i <= 5; ++i) h.record(at_ms(20.0 * i, 0.04 * i, 0.0, true));
  const auto r = h.at(ms(110.0));
  ASSERT_EQ(r.outcome, vision::HeadLookup::ok);
  EXPECT_NEAR(r.angles.pan_rad, 0.22, 1e-12);  // holding would say 0.2: 1.1 degrees off
  h.record(at_ms(120.0, 0.24, 0.0, false));     // at its goal
  EXPECT_NEAR(h.at(ms(130.0)).angles.pan_rad, 0.24, 1e-12);
  EXPECT_EQ(h.at(ms(151.0)).outcome, vision::HeadLookup::too_new);
}

TEST(HeadHistory, RefusesTimesItWouldHaveToGuess) {
  vision::HeadHistory h(std::chrono::milliseconds(30));
  EXPECT_EQ(h.at(ms(0.0)).outcome, vision::HeadLookup::empty);
  h.record(at_ms(100.0, 0.1));
  h.record(at_ms(120.0, 0.2));
  EXPECT_EQ(h.at(ms(99.0)).outcome, vision::HeadLookup::too_old);
  EXPECT_EQ(h.at(ms(151.0)).outcome, vision::HeadLookup::too_new);  // the head read stopped
  EXPECT_EQ(h.at(ms(150.0)).outcome, vision::HeadLookup::ok);
}

TEST(HeadHistory, KeepsTheNewestSamplesAndIgnoresOutOfOrderOnes) {
  vision::HeadHistory h;
  for (std::size_t i = 0; i < vision::HeadHistory::kCapacity + 10; ++i) h.record(at_ms(10.0 * static_cast<double>(i), 0.01 * static_cast<double>(i)));
  EXPECT_EQ(h.size(), vision::HeadHistory::kCapacity);
  EXPECT_EQ(h.at(ms(50.0)).outcome, vision::HeadLookup::too_old);  // overwritten
  EXPECT_NEAR(h.at(ms(705.0)).angles.pan_rad, 0.705, 1e-9);
  h.record(at_ms(500.0, 9.0));  // older than the newest: ignored
  EXPECT_EQ(h.out_of_order(), 1u);
  EXPECT_NEAR(h.at(ms(500.0)).angles.pan_rad, 0.5, 1e-9);
  const auto before = touchline::testing::heap_allocations();
  for (int i = 0; i < 100; ++i) {
    h.record(at_ms(1000.0 + i, 1.0));
    (void)h.at(ms(990.0 + i));
  }
  EXPECT_EQ(touchline::testing::heap_allocations(), before);
}
