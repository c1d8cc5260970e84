// The H-bridge motor: duty magnitude on the PWM channel, sign on the direction line, and
// on a reversal the PWM at zero before the direction line moves.

#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "fake_gpio.hpp"
#include "fake_pwm.hpp"
#include "touchline/drivers/hbridge_motor.hpp"

namespace drivers = touchline::drivers;
namespace hal = touchline::hal;
using touchline::testing::FakeGpio;
using touchline::testing::FakePwmClass;
using touchline::testing::first_line;

namespace {

// Wraps the fake GPIO so that a test sees the moment each output is set.
class RecordingGpio final : public drivers::GpioBackend {
 public:
  RecordingGpio(FakeGpio& inner, std::function<void(bool)> on_set) : inner_(inner), on_set_(std::move(on_set)) {}
  hal::Result<drivers::GpioRequest> request(const drivers::GpioLineSpec& spec, drivers::GpioDirection direction,
                                           bool initial) override {
    auto r = inner_.request(spec, direction, initial);
    if (!r) return r;
    r->line = std::make_unique<Line>(std::move(r->line), on_set_);
    return r;
  }

 private:
  class Line final : public drivers::GpioLine {
   public:
    Line(std::unique_ptr<drivers::GpioLine> inner, std::function<void(bool)> on_set)
        : inner_(std::move(inner)), on_set_(std::move(on_set)) {}
    int event_fd() const override { return inner_->event_fd(); }
    hal::Result<std::size_t> read_events(std::span<drivers::GpioEvent> out) override { return inner_->read_events(out); }
    hal::Result<bool> get() override { return inner_->get(); }
    hal::Result<void> set(bool active) override {
      on_set_(active);
      return inner_->set(active);
    }

   private:
    std::unique_ptr<drivers::GpioLine> inner_;
    std::function<void(bool)> on_set_;
  };
  FakeGpio& inner_;
  std::function<void(bool)> on_set_;
};

struct Rig {
  FakePwmClass pwm{2, true};
  FakeGpio gpio;
  std::vector<std::string> duty_when_direction_set;
  RecordingGpio recording{gpio, [this](bool) { duty_when_direction_set.push_back(first_line(pwm.channel("duty_cycle"))); }};
  drivers::HBridgeConfig config;
  Rig() {
    gpio.add_chip("gpiochip0", "pinctrl-bcm2711", {"GPIO5", "GPIO6"});
    config.pwm.root = pwm.root.string();
    config.pwm.channel = 1;
    config.pwm.period_ns = 40000;
    config.direction = {"gpiochip0", "GPIO5"};
    config.gpio = &recording;
  }
  bool direction_pin() { return gpio.line(0, 0).physical; }
};

}  // namespace

TEST(HBridgeMotor, DutyMagnitudeOnThePwmAndItsSignOnTheDirectionLine) {
  Rig rig;
  drivers::HBridgeMotor motor(rig.config);
  ASSERT_TRUE(motor.open().ok());
  EXPECT_TRUE(rig.gpio.line(0, 0).requested);
  EXPECT_TRUE(rig.gpio.line(0, 0).output);
  ASSERT_TRUE(motor.set_duty(0.5).ok());
  EXPECT_EQ(first_line(rig.pwm.channel("duty_cycle")), "20000");
  EXPECT_FALSE(rig.direction_pin());
  ASSERT_TRUE(motor.set_duty(-0.25).ok());
  EXPECT_EQ(first_line(rig.pwm.channel("duty_cycle")), "10000");
  EXPECT_TRUE(rig.direction_pin());
  // The PWM was at zero when the direction changed, never at the old duty.
  ASSERT_EQ(rig.duty_when_direction_set.size(), 1u);
  EXPECT_EQ(rig.duty_when_direction_set[0], "0");
  // Zero keeps the direction (no needless toggling), and closing stops and releases.
  ASSERT_TRUE(motor.set_duty(0.0).ok());
  EXPECT_TRUE(rig.direction_pin());
  motor.close();
  EXPECT_EQ(first_line(rig.pwm.channel("duty_cycle")), "0");
  EXPECT_EQ(first_line(rig.pwm.channel("enable")), "0");
  EXPECT_FALSE(rig.gpio.line(0, 0).requested);
}

TEST(HBridgeMotor, InvertedWiringReversesTheDirectionLine) {
  Rig rig;
  rig.config.invert = true;
  drivers::HBridgeMotor motor(rig.config);
  ASSERT_TRUE(motor.open().ok());
  ASSERT_TRUE(motor.set_duty(0.5).ok());
  EXPECT_TRUE(rig.direction_pin());
  ASSERT_TRUE(motor.set_duty(-0.5).ok());
  EXPECT_FALSE(rig.direction_pin());
}

TEST(HBridgeMotor, AMissingDirectionLineNamesItAndReleasesThePwm) {
  Rig rig;
  rig.config.direction.line = "GPIO55";
  drivers::HBridgeMotor motor(rig.config);
  const auto r = motor.open();
  ASSERT_FALSE(r.ok());
  EXPECT_NE(std::string(r.error().message()).find("GPIO55"), std::string::npos) << r.error().message();
  EXPECT_EQ(first_line(rig.pwm.channel("enable")), "0");  // the PWM it had opened is off again
  EXPECT_FALSE(motor.set_duty(0.5).ok());
}
