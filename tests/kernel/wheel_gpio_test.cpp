// The wheel drive's GPIO parts against the kernel's gpio-sim: the quadrature encoder's
// reader thread decoding edges of two real GPIO character-device lines, and the H-bridge's
// direction line. The test makes its own gpio-sim chip (three lines: ENC_A, ENC_B, DIR)
// through configfs and removes it at the end, so the other GPIO tests' chip is untouched.
// There is no PWM test driver in Debian's kernel: the H-bridge's PWM is a folder laid out
// as /sys/class/pwm is.
//
// Timing in QEMU is emulated: the test waits for each edge to be decoded before it makes
// the next, and checks counts, never durations.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "fake_pwm.hpp"
#include "sysfs_text.hpp"
#include "touchline/drivers/hbridge_motor.hpp"
#include "touchline/drivers/quadrature_encoder.hpp"

namespace {

using namespace std::chrono_literals;
using touchline::drivers::GpioLineSpec;
using touchline::drivers::QuadratureEncoder;
using touchline::drivers::QuadratureEncoderConfig;

constexpr const char* kLabel = "touchline-wheels";
const std::string kConfig = "/sys/kernel/config/gpio-sim/wheels";

using touchline::testing::read_line;
using touchline::testing::write_text;

class WheelGpio : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::filesystem::create_directories(kConfig + "/bank0");
    write_text(kConfig + "/bank0/num_lines", "3");
    write_text(kConfig + "/bank0/label", kLabel);
    int n = 0;
    for (const char* name : {"ENC_A", "ENC_B", "DIR"}) {
      std::filesystem::create_directory(kConfig + "/bank0/line" + std::to_string(n));
      write_text(kConfig + "/bank0/line" + std::to_string(n) + "/name", name);
      ++n;
    }
    write_text(kConfig + "/live", "1");
  }
  static void TearDownTestSuite() {
    write_text(kConfig + "/live", "0");
    for (int n = 0; n < 3; ++n) std::filesystem::remove(kConfig + "/bank0/line" + std::to_string(n));
    std::filesystem::remove(kConfig + "/bank0");
    std::filesystem::remove(kConfig);
  }
  void SetUp() override {
    dev_ = read_line(kConfig + "/dev_name");
    chip_ = read_line(kConfig + "/bank0/chip_name");
    ASSERT_FALSE(chip_.empty());
    pull(0, false);
    pull(1, false);
  }
  std::string line_dir(unsigned offset) const {
    return "/sys/devices/platform/" + dev_ + "/" + chip_ + "/sim_gpio" + std::to_string(offset);
  }
  void pull(unsigned offset, bool up) const { write_text(line_dir(offset) + "/pull", up ? "pull-up" : "pull-down"); }
  std::string value(unsigned offset) const { return read_line(line_dir(offset) + "/value"); }

  std::string dev_, chip_;
};

// Waits until the encoder has decoded `edges` edges (or 5 s passed).
bool wait_decoded(const QuadratureEncoder& e, std::uint64_t edges) {
  const auto give_up = std::chrono::steady_clock::now() + 5s;
  while (e.edges() < edges && std::chrono::steady_clock::now() < give_up) std::this_thread::sleep_for(2ms);
  return e.edges() >= edges;
}

}  // namespace

TEST_F(WheelGpio, TheQuadratureEncoderCountsForwardAndBackOnRealLines) {
  QuadratureEncoderConfig c;
  c.a = {kLabel, "ENC_A"};
  c.b = {kLabel, "ENC_B"};
  QuadratureEncoder enc(c);
  ASSERT_TRUE(enc.open()) << enc.describe();
  EXPECT_EQ(*enc.count(), 0);
  // Three cycles forward (A leads B), each edge awaited: 12 counts.
  std::uint64_t edges = 0;
  for (int cycle = 0; cycle < 3; ++cycle) {
    for (auto [line, level] : {std::pair{0u, true}, {1u, true}, {0u, false}, {1u, false}}) {
      pull(line, level);
      ASSERT_TRUE(wait_decoded(enc, ++edges)) << "edge " << edges << " not decoded";
    }
  }
  EXPECT_EQ(*enc.count(), 12);
  // Two cycles back (B leads A).
  for (int cycle = 0; cycle < 2; ++cycle) {
    for (auto [line, level] : {std::pair{1u, true}, {0u, true}, {1u, false}, {0u, false}}) {
      pull(line, level);
      ASSERT_TRUE(wait_decoded(enc, ++edges));
    }
  }
  EXPECT_EQ(*enc.count(), 4);
  EXPECT_EQ(enc.missed(), 0u);
  enc.close();
  // Closed, the lines are free again: another request of them succeeds.
  auto again = touchline::drivers::GpioInput::open({kLabel, "ENC_A"});
  EXPECT_TRUE(again) << again.error().message();
}

TEST_F(WheelGpio, AMirroredEncoderCountsTheOtherWay) {
  QuadratureEncoderConfig c;
  c.a = {kLabel, "ENC_A"};
  c.b = {kLabel, "ENC_B"};
  c.invert = true;
  QuadratureEncoder enc(c);
  ASSERT_TRUE(enc.open());
  pull(0, true);
  ASSERT_TRUE(wait_decoded(enc, 1));
  EXPECT_EQ(*enc.count(), -1);
}

TEST_F(WheelGpio, TheEncoderFailsNamingTheLineWhenTheChipGoes) {
  QuadratureEncoderConfig c;
  c.a = {kLabel, "ENC_A"};
  c.b = {kLabel, "ENC_B"};
  QuadratureEncoder enc(c);
  ASSERT_TRUE(enc.open());
  write_text(kConfig + "/live", "0");
  // The reader thread sees the lines go; the count then says so.
  touchline::hal::Result<std::int64_t> r = enc.count();
  const auto give_up = std::chrono::steady_clock::now() + 5s;
  while (r && std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(10ms);
    r = enc.count();
  }
  write_text(kConfig + "/live", "1");
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(std::string(r.error().message()), ::testing::HasSubstr("ENC_A"));
}

TEST_F(WheelGpio, TheHBridgeDirectionLineFollowsTheDutysSign) {
  touchline::testing::FakePwmClass pwm(2, true);
  touchline::drivers::HBridgeConfig c;
  c.pwm.root = pwm.root.string();
  c.pwm.channel = 1;
  c.pwm.period_ns = 40000;
  c.direction = {kLabel, "DIR"};
  touchline::drivers::HBridgeMotor motor(c);
  ASSERT_TRUE(motor.open()) << motor.describe();
  EXPECT_EQ(value(2), "0");
  ASSERT_TRUE(motor.set_duty(-0.5));
  EXPECT_EQ(value(2), "1");
  EXPECT_EQ(touchline::testing::first_line(pwm.channel("duty_cycle")), "20000");
  ASSERT_TRUE(motor.set_duty(0.25));
  EXPECT_EQ(value(2), "0");
  EXPECT_EQ(touchline::testing::first_line(pwm.channel("duty_cycle")), "10000");
  motor.close();
}
