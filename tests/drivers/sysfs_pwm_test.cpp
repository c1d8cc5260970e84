// The sysfs PWM channel against a folder laid out as /sys/class/pwm is: what is written
// to which attribute, in which order matters (zero duty before the period), and the
// errors for a missing chip, a channel out of range and an export that never appears.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "fake_pwm.hpp"
#include "heap_counter.hpp"
#include "touchline/drivers/sysfs_pwm.hpp"

namespace fs = std::filesystem;
using touchline::drivers::SysfsPwm;
using touchline::drivers::SysfsPwmConfig;
using touchline::testing::FakePwmClass;
using touchline::testing::first_line;

namespace {

SysfsPwmConfig config(const fs::path& root) {
  SysfsPwmConfig c;
  c.root = root.string();
  c.chip = 0;
  c.channel = 1;
  c.period_ns = 40000;
  c.export_wait = std::chrono::milliseconds(50);
  return c;
}

}  // namespace

TEST(SysfsPwm, OpensAnExportedChannelAndWritesTheDutyInNanoseconds) {
  FakePwmClass fake(2, true);
  auto pwm = SysfsPwm::open(config(fake.root));
  ASSERT_TRUE(pwm.ok()) << pwm.error().message();
  EXPECT_EQ(first_line(fake.channel("period")), "40000");
  EXPECT_EQ(first_line(fake.channel("polarity")), "normal");
  EXPECT_EQ(first_line(fake.channel("enable")), "1");
  EXPECT_EQ(first_line(fake.channel("duty_cycle")), "0");
  EXPECT_EQ(first_line(fake.root / "pwmchip0" / "export"), "");  // it was exported already: not again

  ASSERT_TRUE(pwm->set_fraction(0.25).ok());
  EXPECT_EQ(first_line(fake.channel("duty_cycle")), "10000");
  ASSERT_TRUE(pwm->set_fraction(2.0).ok());  // clamped
  EXPECT_EQ(first_line(fake.channel("duty_cycle")), "40000");
  ASSERT_TRUE(pwm->set_fraction(-1.0).ok());
  EXPECT_EQ(first_line(fake.channel("duty_cycle")), "0");

  const auto before = touchline::testing::heap_allocations();
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(pwm->set_fraction(i / 100.0).ok());
  EXPECT_EQ(touchline::testing::heap_allocations(), before);
}

TEST(SysfsPwm, ClosingZeroesTheDutyAndDisables) {
  FakePwmClass fake(2, true);
  {
    auto pwm = SysfsPwm::open(config(fake.root));
    ASSERT_TRUE(pwm.ok());
    ASSERT_TRUE(pwm->set_fraction(0.5).ok());
  }
  EXPECT_EQ(first_line(fake.channel("duty_cycle")), "0");
  EXPECT_EQ(first_line(fake.channel("enable")), "0");
}

TEST(SysfsPwm, InvertedPolarity) {
  FakePwmClass fake(2, true);
  auto c = config(fake.root);
  c.inverted = true;
  auto pwm = SysfsPwm::open(c);
  ASSERT_TRUE(pwm.ok());
  EXPECT_EQ(first_line(fake.channel("polarity")), "inversed");
}

TEST(SysfsPwm, AMissingChipNamesWhatIsThere) {
  FakePwmClass fake(2, true);
  auto c = config(fake.root);
  c.chip = 3;
  auto pwm = SysfsPwm::open(c);
  ASSERT_FALSE(pwm.ok());
  const std::string m(pwm.error().message());
  EXPECT_NE(m.find("pwmchip3"), std::string::npos) << m;
  EXPECT_NE(m.find("pwmchip0 (2 channels)"), std::string::npos) << m;
}

TEST(SysfsPwm, AChannelBeyondTheChipIsRefused) {
  FakePwmClass fake(1, false);
  auto pwm = SysfsPwm::open(config(fake.root));
  ASSERT_FALSE(pwm.ok());
  const std::string m(pwm.error().message());
  EXPECT_NE(m.find("has 1 channel(s)"), std::string::npos) << m;
}

TEST(SysfsPwm, ExportsAndTimesOutWhenTheChannelNeverAppears) {
  FakePwmClass fake(2, false);
  auto pwm = SysfsPwm::open(config(fake.root));
  ASSERT_FALSE(pwm.ok());
  EXPECT_EQ(pwm.error().code(), touchline::hal::ErrorCode::timeout);
  EXPECT_EQ(first_line(fake.root / "pwmchip0" / "export"), "1");  // it asked the kernel for channel 1
  EXPECT_EQ(first_line(fake.root / "pwmchip0" / "unexport"), "1");  // and gave it back
}
