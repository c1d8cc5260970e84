// The GPIO lines and devices against the fake seam (support/fake_gpio.hpp): name
// resolution and its errors, active-low, bias, busy lines, the debounced ball-sensor
// device's edges and levels, its health when a line fails, and the output.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <chrono>

#include "fake_gpio.hpp"
#include "heap_counter.hpp"
#include "touchline/drivers/gpio.hpp"
#include "touchline/drivers/gpio_devices.hpp"

namespace {

using namespace std::chrono_literals;
using touchline::drivers::GpioBias;
using touchline::drivers::GpioDigitalInputs;
using touchline::drivers::GpioDigitalOutput;
using touchline::drivers::GpioEvent;
using touchline::drivers::GpioInput;
using touchline::drivers::GpioInputChannel;
using touchline::drivers::GpioLineSpec;
using touchline::drivers::GpioOutput;
using touchline::hal::ErrorCode;
using touchline::hal::HealthState;
using touchline::hal::Timestamp;
using touchline::testing::FakeGpio;
using ::testing::HasSubstr;

class TestClock final : public touchline::hal::Clock {
 public:
  Timestamp now() const override { return now_; }
  void sleep_until(Timestamp t) override { now_ = std::max(now_, t); }
  bool is_virtual() const override { return true; }
  void set(Timestamp t) { now_ = t; }

 private:
  Timestamp now_{};
};

Timestamp ms(double t) { return Timestamp::from_seconds(t / 1e3); }

class GpioTest : public ::testing::Test {
 protected:
  GpioTest() {
    gpio.add_chip("gpiochip0", "pinctrl-bcm2711", {"ID_SDA", "ID_SCL", "GPIO2", "GPIO3", "GPIO4", "GPIO5", "GPIO6", ""});
    gpio.add_chip("gpiochip1", "raspberrypi-exp-gpio", {"BT_ON", "WL_ON"});
  }
  FakeGpio gpio;
};

TEST_F(GpioTest, RequestsByChipNameLabelOrPathAndByLineNameOrOffset) {
  for (const char* chip : {"gpiochip0", "pinctrl-bcm2711", "/dev/gpiochip0"}) {
    for (const char* line : {"GPIO4", "4"}) {
      auto in = GpioInput::open({chip, line}, gpio);
      ASSERT_TRUE(in) << chip << " " << line << ": " << in.error().message();
      EXPECT_EQ(in->describe(), "gpiochip0 line 4 (GPIO4)");
      EXPECT_TRUE(gpio.line(0, 4).requested);
    }
  }
  EXPECT_FALSE(gpio.line(0, 4).requested);  // released with the GpioInput
  auto unnamed = GpioInput::open({"gpiochip0", "7"}, gpio);
  ASSERT_TRUE(unnamed);
  EXPECT_EQ(unnamed->describe(), "gpiochip0 line 7");
  auto other = GpioInput::open({"raspberrypi-exp-gpio", "WL_ON"}, gpio);
  ASSERT_TRUE(other);
  EXPECT_EQ(other->describe(), "gpiochip1 line 1 (WL_ON)");
}

TEST_F(GpioTest, UnknownChipListsTheChips) {
  auto in = GpioInput::open({"gpiochip7", "GPIO4"}, gpio);
  ASSERT_FALSE(in);
  EXPECT_EQ(in.error().code(), ErrorCode::disconnected);
  EXPECT_THAT(std::string(in.error().message()), HasSubstr("gpiochip7 line GPIO4: no such GPIO chip"));
  EXPECT_THAT(std::string(in.error().message()),
              HasSubstr("chips are: gpiochip0 (pinctrl-bcm2711), gpiochip1 (raspberrypi-exp-gpio)"));
  auto typo = GpioInput::open({"pinctrl-bcm2771", "GPIO4"}, gpio);
  ASSERT_FALSE(typo);
  EXPECT_THAT(std::string(typo.error().message()), HasSubstr("did you mean 'pinctrl-bcm2711'?"));
}

TEST_F(GpioTest, NoChipsAtAllSaysSo) {
  FakeGpio none;
  auto in = GpioInput::open({"gpiochip0", "GPIO17"}, none);
  ASSERT_FALSE(in);
  EXPECT_THAT(std::string(in.error().message()), HasSubstr("gpiochip0 line GPIO17: no such GPIO chip: this machine has none (no /dev/gpiochip*)"));
}

TEST_F(GpioTest, UnknownLineListsTheLines) {
  auto in = GpioInput::open({"gpiochip0", "GPIO99"}, gpio);
  ASSERT_FALSE(in);
  EXPECT_EQ(in.error().code(), ErrorCode::disconnected);
  EXPECT_THAT(std::string(in.error().message()),
              HasSubstr("gpiochip0: no line 'GPIO99' (pinctrl-bcm2711, 8 lines)"));
  EXPECT_THAT(std::string(in.error().message()), HasSubstr("lines are: ID_SDA, ID_SCL, GPIO2"));
  auto typo = GpioInput::open({"gpiochip0", "GPI04"}, gpio);
  ASSERT_FALSE(typo);
  EXPECT_THAT(std::string(typo.error().message()), HasSubstr("did you mean 'GPIO4'?"));
  auto far = GpioInput::open({"gpiochip0", "8"}, gpio);
  ASSERT_FALSE(far);
  EXPECT_THAT(std::string(far.error().message()), HasSubstr("no line 8: pinctrl-bcm2711 has 8 lines (offsets 0 to 7)"));
}

TEST_F(GpioTest, BusyLineAndRefusedBiasAreClearErrors) {
  auto first = GpioInput::open({"gpiochip0", "GPIO4", false, GpioBias::as_is, "roller"}, gpio);
  ASSERT_TRUE(first);
  auto second = GpioInput::open({"gpiochip0", "GPIO4"}, gpio);
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().code(), ErrorCode::io);
  EXPECT_THAT(std::string(second.error().message()), HasSubstr("gpiochip0 line 4 (GPIO4): busy: held by 'roller'"));
  gpio.add_chip("gpiochip2", "old-kernel", {"A"}).refuses_bias = true;
  auto biased = GpioInput::open({"gpiochip2", "A", false, GpioBias::pull_up}, gpio);
  ASSERT_FALSE(biased);
  EXPECT_EQ(biased.error().code(), ErrorCode::not_supported);
}

TEST_F(GpioTest, ActiveLowInvertsLevelsAndEdges) {
  auto in = GpioInput::open({"gpiochip0", "GPIO5", true}, gpio);
  ASSERT_TRUE(in);
  ASSERT_TRUE(in->level());
  EXPECT_TRUE(*in->level());  // the pin is low: active
  gpio.drive(0, 5, true, ms(1));
  EXPECT_FALSE(*in->level());
  std::array<GpioEvent, 4> ev{};
  auto n = in->read_events(ev);
  ASSERT_TRUE(n);
  ASSERT_EQ(*n, 1u);
  EXPECT_FALSE(ev[0].active);
  EXPECT_EQ(ev[0].stamp, ms(1));
}

TEST_F(GpioTest, ReadEventsDrainsInOrderUpToTheSpan) {
  auto in = GpioInput::open({"gpiochip0", "GPIO6"}, gpio);
  ASSERT_TRUE(in);
  for (int i = 1; i <= 5; ++i) gpio.drive(0, 6, i % 2 == 1, ms(i));
  std::array<GpioEvent, 3> ev{};
  ASSERT_EQ(*in->read_events(ev), 3u);
  EXPECT_EQ(ev[0].stamp, ms(1));
  EXPECT_TRUE(ev[0].active);
  EXPECT_FALSE(ev[1].active);
  EXPECT_EQ(ev[2].stamp, ms(3));
  ASSERT_EQ(*in->read_events(ev), 2u);
  EXPECT_EQ(ev[1].stamp, ms(5));
  EXPECT_EQ(*in->read_events(ev), 0u);
}

TEST_F(GpioTest, OutputStartsAtItsInitialLevelAndAppliesActiveLow) {
  auto out = GpioOutput::open({"gpiochip0", "GPIO2", true}, false, gpio);
  ASSERT_TRUE(out);
  EXPECT_TRUE(gpio.line(0, 2).physical);  // inactive on an active-low line is high
  EXPECT_FALSE(out->commanded());
  ASSERT_TRUE(out->set(true));
  EXPECT_FALSE(gpio.line(0, 2).physical);
  EXPECT_TRUE(out->commanded());
  EXPECT_EQ(out->describe(), "gpiochip0 line 2 (GPIO2)");
}

class BallSensorsTest : public GpioTest {
 protected:
  GpioDigitalInputs make(touchline::hal::Duration debounce = 5ms) {
    return GpioDigitalInputs("ball_sensors",
                             {{"ball_left", {"gpiochip0", "GPIO2", true}}, {"ball_right", {"gpiochip0", "GPIO3", true}}},
                             debounce, clock, gpio);
  }
  // Idle IR detectors pull their output high (active-low: the ball pulls it down).
  void SetUp() override {
    gpio.drive(0, 2, true, {});
    gpio.drive(0, 3, true, {});
  }
  TestClock clock;
};

TEST_F(BallSensorsTest, ABounceBurstIsOneCleanEdgeStampedAtItsStart) {
  auto balls = make();
  ASSERT_TRUE(balls.configure());
  ASSERT_TRUE(balls.start());
  EXPECT_FALSE(balls.read(0)->active);
  // The ball arrives at 10 ms with the detector's output bouncing for 2 ms.
  gpio.drive(0, 2, false, ms(10));
  gpio.drive(0, 2, true, ms(10.5));
  gpio.drive(0, 2, false, ms(11));
  gpio.drive(0, 2, true, ms(11.2));
  gpio.drive(0, 2, false, ms(12));
  std::array<touchline::hal::DigitalEdge, 8> edges{};
  clock.set(ms(16.9));  // less than the hold after the last bounce: not certain yet
  EXPECT_EQ(*balls.read_edges(edges), 0u);
  EXPECT_FALSE(balls.read(0)->active);
  clock.set(ms(17));
  ASSERT_EQ(*balls.read_edges(edges), 1u);
  EXPECT_EQ(edges[0].channel, 0u);
  EXPECT_TRUE(edges[0].active);
  EXPECT_EQ(edges[0].stamp, ms(10));
  EXPECT_TRUE(balls.read(0)->active);
  EXPECT_FALSE(balls.read(1)->active);
  EXPECT_EQ(balls.health().state, HealthState::ok);
}

TEST_F(BallSensorsTest, AGlitchGivesNoEdge) {
  auto balls = make();
  ASSERT_TRUE(balls.configure());
  ASSERT_TRUE(balls.start());
  gpio.drive(0, 3, false, ms(5));
  gpio.drive(0, 3, true, ms(6));
  clock.set(ms(20));
  std::array<touchline::hal::DigitalEdge, 8> edges{};
  EXPECT_EQ(*balls.read_edges(edges), 0u);
  EXPECT_FALSE(balls.read(1)->active);
  EXPECT_EQ(balls.glitches(1), 1u);
}

TEST_F(BallSensorsTest, EdgesOfBothLinesComeInTimeOrderAndWaitWhenTheSpanIsShort) {
  auto balls = make(0ms);
  ASSERT_TRUE(balls.configure());
  ASSERT_TRUE(balls.start());
  gpio.drive(0, 3, false, ms(1));  // right sees the ball first
  gpio.drive(0, 2, false, ms(2));
  gpio.drive(0, 3, true, ms(3));
  gpio.drive(0, 2, true, ms(4));
  clock.set(ms(5));
  std::array<touchline::hal::DigitalEdge, 3> edges{};
  ASSERT_EQ(*balls.read_edges(edges), 3u);
  EXPECT_EQ(edges[0].channel, 1u);
  EXPECT_EQ(edges[0].stamp, ms(1));
  EXPECT_EQ(edges[1].channel, 0u);
  EXPECT_EQ(edges[2].channel, 1u);
  EXPECT_FALSE(edges[2].active);
  ASSERT_EQ(*balls.read_edges(edges), 1u);  // the fourth waited
  EXPECT_EQ(edges[0].channel, 0u);
  EXPECT_EQ(edges[0].stamp, ms(4));
  EXPECT_EQ(*balls.read_edges(edges), 0u);
}

TEST_F(BallSensorsTest, EdgesBeforeStartAreDroppedAndTheLevelIsTakenAtStart) {
  auto balls = make(0ms);
  ASSERT_TRUE(balls.configure());
  gpio.drive(0, 2, false, ms(1));  // the ball is already there when the robot starts
  ASSERT_TRUE(balls.start());
  std::array<touchline::hal::DigitalEdge, 4> edges{};
  clock.set(ms(2));
  EXPECT_EQ(*balls.read_edges(edges), 0u);
  EXPECT_TRUE(balls.read(0)->active);
}

TEST_F(BallSensorsTest, AFailingLineDegradesHealthAndNamesTheLine) {
  auto balls = make();
  ASSERT_TRUE(balls.configure());
  ASSERT_TRUE(balls.start());
  gpio.line(0, 3).read_error = touchline::hal::Error(ErrorCode::disconnected, "gpiochip0 line 3 (GPIO3)", "reading events: No such device");
  clock.set(ms(1));
  auto left = balls.read(0);
  EXPECT_TRUE(left);  // the other line still reads
  auto right = balls.read(1);
  ASSERT_FALSE(right);
  EXPECT_THAT(std::string(right.error().message()), HasSubstr("gpiochip0 line 3 (GPIO3)"));
  EXPECT_EQ(balls.health().state, HealthState::failed);  // disconnected fails at once
  ASSERT_TRUE(balls.health().last_error);
  EXPECT_THAT(std::string(balls.health().last_error->message()), HasSubstr("ball_sensors: gpiochip0 line 3"));
}

TEST_F(BallSensorsTest, AnIoErrorDegrades) {
  auto balls = make();
  ASSERT_TRUE(balls.configure());
  ASSERT_TRUE(balls.start());
  gpio.line(0, 2).read_error = touchline::hal::Error(ErrorCode::io, "gpiochip0 line 2 (GPIO2)", "reading events: EIO");
  clock.set(ms(1));
  EXPECT_FALSE(balls.read(0));
  EXPECT_EQ(balls.health().state, HealthState::degraded);
}

TEST_F(BallSensorsTest, ConfigureFailsWithTheLineThatIsMissing) {
  GpioDigitalInputs balls("ball_sensors", {{"a", {"gpiochip0", "GPIO2"}}, {"b", {"gpiochip0", "GPIO42"}}}, 5ms, clock,
                          gpio);
  auto r = balls.configure();
  ASSERT_FALSE(r);
  EXPECT_THAT(std::string(r.error().message()), HasSubstr("ball_sensors: channel b: gpiochip0: no line 'GPIO42'"));
  EXPECT_FALSE(gpio.line(0, 2).requested);  // what was requested before is released
}

TEST_F(BallSensorsTest, ReadingAllocatesNothing) {
  auto balls = make();
  ASSERT_TRUE(balls.configure());
  ASSERT_TRUE(balls.start());
  for (int i = 0; i < 20; ++i) gpio.drive(0, 2, i % 2 == 0, ms(i));
  std::array<touchline::hal::DigitalEdge, 8> edges{};
  const auto before = touchline::testing::heap_allocations();
  for (int t = 20; t < 60; ++t) {
    clock.set(ms(t));
    (void)balls.read_edges(edges);
    (void)balls.read(0);
    (void)balls.read(1);
  }
  EXPECT_EQ(touchline::testing::heap_allocations(), before);
}

TEST_F(GpioTest, DigitalOutputIsOffUntilWrittenAndOffAfterStop) {
  GpioDigitalOutput roller("roller", {"gpiochip0", "GPIO6"}, gpio);
  ASSERT_TRUE(roller.configure());
  EXPECT_FALSE(gpio.line(0, 6).physical);
  ASSERT_TRUE(roller.start());
  ASSERT_TRUE(roller.write(true));
  EXPECT_TRUE(gpio.line(0, 6).physical);
  EXPECT_TRUE(roller.commanded());
  EXPECT_EQ(roller.line_description(), "gpiochip0 line 6 (GPIO6)");
  ASSERT_TRUE(roller.stop());
  EXPECT_FALSE(gpio.line(0, 6).physical);
}

}  // namespace

namespace {

// The kernel keeps 16 events per line: a line that bounced more between two reads loses
// the newest, and the events end at a level that is not the line's. The device notices
// (the level is asked each read) and, when the difference is still there at the next
// read, takes the line's level as a raw edge then.
TEST_F(BallSensorsTest, LevelsLostWithDroppedEventsAreResynced) {
  auto balls = make(0ms);
  ASSERT_TRUE(balls.configure());
  ASSERT_TRUE(balls.start());
  auto& left = gpio.line(0, 2);
  gpio.drive(0, 2, false, ms(1));  // ball in (active-low): queued
  left.requested = false;          // the fake queues nothing while a line is not requested:
  gpio.drive(0, 2, true, ms(2));   // these two edges are the ones the kernel dropped
  gpio.drive(0, 2, false, ms(3));
  gpio.drive(0, 2, true, ms(4));   // the line ends high: no ball
  left.requested = true;
  std::array<touchline::hal::DigitalEdge, 8> edges{};
  clock.set(ms(10));
  ASSERT_EQ(*balls.read_edges(edges), 1u);  // the one edge the events tell
  EXPECT_TRUE(edges[0].active);
  EXPECT_TRUE(balls.read(0)->active);  // the first difference may be an edge in flight
  EXPECT_EQ(balls.resyncs(), 0u);
  clock.set(ms(15));
  ASSERT_EQ(*balls.read_edges(edges), 1u);  // still different: the line's level wins
  EXPECT_FALSE(edges[0].active);
  EXPECT_EQ(edges[0].stamp, ms(15));
  EXPECT_FALSE(balls.read(0)->active);
  EXPECT_EQ(balls.resyncs(), 1u);
}

// An edge that comes between the drain and the level check is read the next time: no resync.
TEST_F(BallSensorsTest, AnEdgeInFlightIsNoResync) {
  auto balls = make(0ms);
  ASSERT_TRUE(balls.configure());
  ASSERT_TRUE(balls.start());
  auto& left = gpio.line(0, 2);
  left.requested = false;  // the pin goes low, its event not yet queued
  gpio.drive(0, 2, false, ms(1));
  left.requested = true;
  std::array<touchline::hal::DigitalEdge, 8> edges{};
  clock.set(ms(2));
  EXPECT_EQ(*balls.read_edges(edges), 0u);
  left.events.push_back({true, ms(1)});  // the event arrives
  clock.set(ms(3));
  ASSERT_EQ(*balls.read_edges(edges), 1u);
  EXPECT_EQ(edges[0].stamp, ms(1));
  EXPECT_EQ(balls.resyncs(), 0u);
}

}  // namespace
