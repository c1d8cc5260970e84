#pragma once
// A folder laid out as /sys/class/pwm is, with one chip (pwmchip0) and optionally its
// channel 1 exported, for the tests of the sysfs PWM channel and what drives it.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace touchline::testing {

namespace fs = std::filesystem;

inline std::string first_line(const fs::path& f) {
  std::ifstream in(f);
  std::string s;
  std::getline(in, s);
  return s;
}

inline void put(const fs::path& f, const std::string& text) { std::ofstream(f) << text; }

struct FakePwmClass {
  fs::path root;
  explicit FakePwmClass(int channels, bool exported) {
    root = fs::temp_directory_path() / ("touchline-pwm-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root);
    const fs::path chip = root / "pwmchip0";
    fs::create_directories(chip);
    put(chip / "npwm", std::to_string(channels) + "\n");
    put(chip / "export", "");
    put(chip / "unexport", "");
    if (exported) {
      const fs::path ch = chip / "pwm1";
      fs::create_directories(ch);
      for (const char* f : {"period", "duty_cycle", "polarity", "enable"}) put(ch / f, "");
    }
  }
  ~FakePwmClass() { fs::remove_all(root); }
  fs::path channel(const char* file) const { return root / "pwmchip0" / "pwm1" / file; }
};

}  // namespace touchline::testing
