// The pan/tilt head on two Dynamixel servos, against the bus emulator in virtual time:
// the real driver and bus code, the emulator's bytes.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "touchline/drivers/dynamixel_pan_tilt.hpp"
#include "touchline/executive/virtual_clock.hpp"
#include "touchline/mocks/dxl_bus_emulator.hpp"
#include "touchline/mocks/dxl_emulator_transport.hpp"

namespace dxl = touchline::dynamixel;
namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
namespace drivers = touchline::drivers;
using ::testing::HasSubstr;
using namespace std::chrono_literals;

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

struct Head {
  touchline::executive::VirtualClock clock;
  mocks::DxlBusEmulator* emulator = nullptr;  // owned by the transport, which the head owns
  std::unique_ptr<drivers::DynamixelPanTilt> head;

  explicit Head(dxl::Protocol protocol = dxl::Protocol::v1, const char* model = "AX-12A",
                const char* servos = "AX-12A:1,AX-12A:2", drivers::DynamixelPanTiltConfig c = {}) {
    c.protocol = protocol;
    c.model = dxl::find_model(model, protocol);
    const double middle = protocol == dxl::Protocol::v1 ? 512 * 300.0 / 1023.0 * kDeg : 2048 * 2 * std::numbers::pi / 4096;
    c.pan.zero_rad = middle;
    c.tilt.zero_rad = middle;
    if (c.limits.max_speed_rad_s == 0.0) c.limits = {-90 * kDeg, 90 * kDeg, -45 * kDeg, 30 * kDeg, 300 * kDeg};
    auto list = mocks::parse_servo_list(servos);
    EXPECT_TRUE(list.ok());
    auto bus = std::make_unique<mocks::DxlBusEmulator>(protocol, *list, 1'000'000);
    emulator = bus.get();
    auto transport = std::make_shared<std::unique_ptr<hal::ByteTransport>>(
        std::make_unique<mocks::EmulatorTransport>(std::move(bus), clock));
    head = std::make_unique<drivers::DynamixelPanTilt>(
        "pan_tilt", [transport]() -> hal::Result<std::unique_ptr<hal::ByteTransport>> {
          if (!*transport) return hal::Error(hal::ErrorCode::disconnected, "line", "opened twice");
          return std::move(*transport);
        },
        c);
  }
  void at(double seconds) { clock.sleep_until(hal::Timestamp::from_seconds(seconds)); }
};
}  // namespace

TEST(DynamixelPanTilt, ConfiguresStartsAndHoldsWhereItIs) {
  Head h;
  auto report = h.head->configure();
  ASSERT_TRUE(report.ok()) << report.error().message();
  EXPECT_EQ(report->outcome, hal::ConfigureReport::Outcome::valid);
  ASSERT_TRUE(h.head->start().ok());
  EXPECT_EQ(h.emulator->read_item(1, "torque_enable"), 1);
  EXPECT_EQ(h.emulator->read_item(2, "torque_enable"), 1);
  // The emulated servos start at the middle of their range: the head at zero.
  auto s = h.head->read_state(20ms);
  ASSERT_TRUE(s.ok()) << s.error().message();
  EXPECT_NEAR(s->pan_rad, 0.0, 0.3 * kDeg);
  EXPECT_NEAR(s->tilt_rad, 0.0, 0.3 * kDeg);
  ASSERT_TRUE(h.head->stop().ok());
  EXPECT_EQ(h.emulator->read_item(1, "torque_enable"), 0);
}

TEST(DynamixelPanTilt, ACommandWritesTheGoalsAndTheHeadGetsThere) {
  Head h;
  ASSERT_TRUE(h.head->configure().ok());
  ASSERT_TRUE(h.head->start().ok());
  ASSERT_TRUE(h.head->command({30 * kDeg, -20 * kDeg, 90 * kDeg}).ok());
  // The middle (512) plus 30 degrees, and less 20, in AX counts of 300/1023 degrees.
  EXPECT_EQ(h.emulator->read_item(1, "goal_position"), std::llround(512 + 30 * 1023.0 / 300.0));
  EXPECT_EQ(h.emulator->read_item(2, "goal_position"), std::llround(512 - 20 * 1023.0 / 300.0));
  h.at(0.1);
  auto moving = h.head->read_state(20ms);
  ASSERT_TRUE(moving.ok());
  EXPECT_TRUE(moving->moving);
  EXPECT_GT(moving->pan_rad, 3 * kDeg);  // under way at about 90 deg/s
  EXPECT_LT(moving->pan_rad, 15 * kDeg);
  h.at(1.0);
  auto there = h.head->read_state(20ms);
  ASSERT_TRUE(there.ok());
  EXPECT_NEAR(there->pan_rad, 30 * kDeg, 0.3 * kDeg);
  EXPECT_NEAR(there->tilt_rad, -20 * kDeg, 0.3 * kDeg);
  EXPECT_FALSE(there->moving);
  // Stamped when the pan servo answered: on the line, a little after the clock's instant
  // (virtual time stands still while a task runs; the line's exchanges do not).
  EXPECT_GE(there->stamp, h.clock.now());
  EXPECT_LT(there->stamp, h.clock.now() + 10ms);
  EXPECT_EQ(h.head->health().state, hal::HealthState::ok);
}

TEST(DynamixelPanTilt, AGoalOutsideTheLimitsIsRefusedNotClamped) {
  Head h;
  ASSERT_TRUE(h.head->configure().ok());
  ASSERT_TRUE(h.head->start().ok());
  const auto before = h.emulator->read_item(1, "goal_position");
  auto r = h.head->command({100 * kDeg, 0.0, 0.0});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code(), hal::ErrorCode::invalid_argument);
  EXPECT_EQ(h.emulator->read_item(1, "goal_position"), before);
}

TEST(DynamixelPanTilt, AReversedAxisTurnsTheOtherWay) {
  drivers::DynamixelPanTiltConfig c;
  c.tilt.direction = -1;
  Head h(dxl::Protocol::v1, "AX-12A", "AX-12A:1,AX-12A:2", c);
  ASSERT_TRUE(h.head->configure().ok());
  ASSERT_TRUE(h.head->start().ok());
  ASSERT_TRUE(h.head->command({0.0, 20 * kDeg, 0.0}).ok());
  EXPECT_EQ(h.emulator->read_item(2, "goal_position"), std::llround(512 - 20 * 1023.0 / 300.0));
  h.at(1.0);
  EXPECT_NEAR(h.head->read_state(20ms)->tilt_rad, 20 * kDeg, 0.3 * kDeg);
}

TEST(DynamixelPanTilt, TheWrongModelIsNamed) {
  Head h(dxl::Protocol::v1, "AX-12A", "AX-18A:1,AX-12A:2");
  auto r = h.head->configure();
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(std::string(r.error().message()), "pan_tilt: ID 1 is a AX-18A (model number 18), the board says AX-12A");
}

TEST(DynamixelPanTilt, ServoLimitsNarrowerThanTheBoardsAreAnAdjustment) {
  Head h;
  // Pan servo limited to 100..200 degrees: the head to -50..+50.
  h.emulator->write_item(1, "cw_angle_limit", std::llround(100.0 / 300.0 * 1023.0));
  h.emulator->write_item(1, "ccw_angle_limit", std::llround(200.0 / 300.0 * 1023.0));
  auto r = h.head->configure();
  ASSERT_TRUE(r.ok()) << r.error().message();
  EXPECT_EQ(r->outcome, hal::ConfigureReport::Outcome::adjusted);
  // 341 and 682 counts: 100.0 and 200.0 degrees, less the middle's 150.15.
  EXPECT_EQ(r->adjustments,
            "pan minimum -90.0 deg raised to the servo's -50.1 deg; pan maximum 90.0 deg lowered to the servo's 49.9 deg");
  EXPECT_NEAR(h.head->limits().pan_max_rad, 49.85 * kDeg, 0.01 * kDeg);
}

TEST(DynamixelPanTilt, ASilentServoTimesOutAndTheHeadFailsThenRecovers) {
  Head h;
  ASSERT_TRUE(h.head->configure().ok());
  ASSERT_TRUE(h.head->start().ok());
  mocks::ServoFaults silent;
  silent.silent = true;
  h.emulator->set_faults(2, silent);
  for (int i = 1; i <= 5; ++i) {
    h.at(0.02 * i);
    auto r = h.head->read_state(20ms);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code(), hal::ErrorCode::timeout);
    EXPECT_THAT(std::string(r.error().message()), HasSubstr("ID 2: no status packet"));
  }
  EXPECT_EQ(h.head->health().state, hal::HealthState::failed);
  h.emulator->set_faults(2, {});
  for (int i = 0; i < 10; ++i) {
    h.at(0.2 + 0.02 * i);
    ASSERT_TRUE(h.head->read_state(20ms).ok());
  }
  EXPECT_EQ(h.head->health().state, hal::HealthState::ok);
}

TEST(DynamixelPanTilt, AfterAnOverloadTheHeadBacksOffAndReEnablesTorque) {
  Head h;
  ASSERT_TRUE(h.head->configure().ok());
  ASSERT_TRUE(h.head->start().ok());
  mocks::ServoFaults overload;
  overload.overload = true;
  h.emulator->set_faults(1, overload);
  h.at(0.1);
  auto r = h.head->read_state(20ms);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code(), hal::ErrorCode::device_fault);
  EXPECT_THAT(std::string(r.error().message()), HasSubstr("ID 1 reports overload; recovery in 500 ms"));
  EXPECT_EQ(h.head->health().state, hal::HealthState::failed);
  // An AX's overload shutdown sets its torque limit to 0 until torque is enabled again.
  h.at(0.3);  // still backing off
  EXPECT_FALSE(h.head->read_state(20ms).ok());
  EXPECT_EQ(h.emulator->read_item(1, "torque_limit"), 0);
  h.at(0.7);  // past the back-off: torque on again, which clears a 1.0 servo's overload
  auto back = h.head->read_state(20ms);
  ASSERT_TRUE(back.ok()) << back.error().message();
  EXPECT_EQ(h.emulator->read_item(1, "torque_limit"), h.emulator->read_item(1, "max_torque"));
  EXPECT_FALSE(h.emulator->faults(1).overload);
  EXPECT_EQ(h.head->recoveries(), 1u);
  EXPECT_EQ(std::string(h.head->last_recovery()), "ID 1 overload: torque re-enabled after 500 ms");
}

TEST(DynamixelPanTilt, ProtocolTwoServosAreRebootedAfterAHardwareError) {
  Head h(dxl::Protocol::v2, "XL430-W250", "XL430-W250:1,XL430-W250:2");
  ASSERT_TRUE(h.head->configure().ok());
  ASSERT_TRUE(h.head->start().ok());
  ASSERT_TRUE(h.head->command({10 * kDeg, 0.0, 0.0}).ok());
  h.at(0.5);
  EXPECT_NEAR(h.head->read_state(20ms)->pan_rad, 10 * kDeg, 0.2 * kDeg);
  mocks::ServoFaults hot;
  hot.overheat = true;
  h.emulator->set_faults(2, hot);
  h.at(0.6);
  auto r = h.head->read_state(20ms);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code(), hal::ErrorCode::device_fault);
  h.at(1.2);
  auto back = h.head->read_state(20ms);
  ASSERT_TRUE(back.ok()) << back.error().message();
  EXPECT_EQ(std::string(h.head->last_recovery()), "ID 2 hardware alert: rebooted, torque re-enabled after 500 ms");
  EXPECT_FALSE(h.emulator->faults(2).overheat);
}

TEST(DynamixelPanTilt, ATimeoutTooShortForTheRepliesIsRefusedAtOnce) {
  Head h;
  ASSERT_TRUE(h.head->configure().ok());
  ASSERT_TRUE(h.head->start().ok());
  auto r = h.head->read_state(100us);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code(), hal::ErrorCode::invalid_argument);
  EXPECT_THAT(std::string(r.error().message()), HasSubstr("shorter than the"));
}

namespace {
// A line that can be unplugged: the emulator's transport behind a switch, as a USB adapter
// is behind its cable. While unplugged every call is `disconnected`, reopen() included.
class UnpluggableLine final : public hal::ByteTransport {
 public:
  UnpluggableLine(std::unique_ptr<hal::ByteTransport> inner, const bool& unplugged)
      : inner_(std::move(inner)), unplugged_(unplugged) {}
  hal::Result<void> write_all(std::span<const std::uint8_t> bytes) override {
    if (unplugged_) return gone();
    return inner_->write_all(bytes);
  }
  hal::Result<std::size_t> read_some(std::span<std::uint8_t> into, hal::Timestamp deadline) override {
    if (unplugged_) return gone();
    return inner_->read_some(into, deadline);
  }
  void discard_input() override { inner_->discard_input(); }
  hal::Timestamp now() const override { return inner_->now(); }
  std::uint32_t baud_rate() const override { return inner_->baud_rate(); }
  hal::Result<void> reopen() override {
    ++reopen_calls;
    if (unplugged_) return gone();
    return inner_->reopen();
  }
  std::string_view describe() const override { return "/dev/ttyACM0"; }
  int reopen_calls = 0;

 private:
  static hal::Error gone() { return hal::Error(hal::ErrorCode::disconnected, "/dev/ttyACM0", "device gone"); }
  std::unique_ptr<hal::ByteTransport> inner_;
  const bool& unplugged_;
};
}  // namespace

TEST(DynamixelPanTilt, ALostLineIsReopenedAtMostEveryIntervalAndTorqueComesBack) {
  touchline::executive::VirtualClock clock;
  bool unplugged = false;
  auto bus = std::make_unique<mocks::DxlBusEmulator>(dxl::Protocol::v1, *mocks::parse_servo_list("AX-12A:1,AX-12A:2"),
                                                     1'000'000);
  auto* emulator = bus.get();
  auto line = std::make_unique<UnpluggableLine>(std::make_unique<mocks::EmulatorTransport>(std::move(bus), clock),
                                                unplugged);
  auto* wire = line.get();
  auto pending = std::make_shared<std::unique_ptr<hal::ByteTransport>>(std::move(line));
  drivers::DynamixelPanTiltConfig c;
  c.protocol = dxl::Protocol::v1;
  c.model = dxl::find_model("AX-12A", dxl::Protocol::v1);
  c.pan.zero_rad = c.tilt.zero_rad = 512 * 300.0 / 1023.0 * kDeg;
  c.limits = {-90 * kDeg, 90 * kDeg, -45 * kDeg, 30 * kDeg, 300 * kDeg};
  c.reopen_interval = 500ms;
  drivers::DynamixelPanTilt head(
      "pan_tilt", [pending]() -> hal::Result<std::unique_ptr<hal::ByteTransport>> { return std::move(*pending); }, c);
  ASSERT_TRUE(head.configure().ok());
  ASSERT_TRUE(head.start().ok());
  ASSERT_TRUE(head.command({10 * kDeg, 0.0, 1.0}).ok());

  // Unplugged; the servos lose power with the adapter (torque off).
  unplugged = true;
  emulator->write_item(1, "torque_enable", 0);
  emulator->write_item(2, "torque_enable", 0);
  auto lost = head.command({10 * kDeg, 0.0, 1.0});
  ASSERT_FALSE(lost.ok());
  EXPECT_EQ(lost.error().code(), hal::ErrorCode::disconnected);
  EXPECT_EQ(head.health().state, hal::HealthState::failed);
  const hal::Timestamp lost_at = wire->now();
  clock.sleep_until(lost_at + 100ms);
  auto waiting = head.read_state(50ms);
  ASSERT_FALSE(waiting.ok());
  EXPECT_THAT(std::string(waiting.error().message()), HasSubstr("pan_tilt: /dev/ttyACM0 lost; next reopen in 400 ms"));
  EXPECT_EQ(wire->reopen_calls, 0) << "not before the interval";
  clock.sleep_until(lost_at + 500ms);
  auto still = head.command({10 * kDeg, 0.0, 1.0});
  ASSERT_FALSE(still.ok());
  EXPECT_EQ(wire->reopen_calls, 1);
  EXPECT_THAT(std::string(still.error().message()), HasSubstr("pan_tilt: /dev/ttyACM0: device gone"));

  // Plugged in again: the next try after the interval reopens and turns torque on.
  unplugged = false;
  clock.sleep_until(lost_at + 1000ms);
  auto back = head.command({-20 * kDeg, 5 * kDeg, 1.0});
  ASSERT_TRUE(back.ok()) << back.error().message();
  EXPECT_EQ(wire->reopen_calls, 2);
  EXPECT_EQ(head.reopens(), 1u);
  EXPECT_EQ(emulator->read_item(1, "torque_enable"), 1);
  EXPECT_EQ(emulator->read_item(2, "torque_enable"), 1);
  EXPECT_EQ(emulator->read_item(1, "goal_position"), std::llround(512 - 20 * 1023.0 / 300.0));
  for (int i = 0; i < 12; ++i) {
    clock.sleep_until(clock.now() + 20ms);
    ASSERT_TRUE(head.read_state(50ms).ok());
  }
  EXPECT_EQ(head.health().state, hal::HealthState::ok);
}
