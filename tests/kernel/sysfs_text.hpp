#pragma once
// Reading and writing the one-line text files of sysfs and configfs from a guest test
// (gpio-sim's `pull` and `value`, its configfs chip description).

#include <gtest/gtest.h>

#include <fstream>
#include <string>

namespace touchline::testing {

inline std::string read_line(const std::string& path) {
  std::ifstream in(path);
  std::string s;
  std::getline(in, s);
  return s;
}

// Fails the test when the file does not take the text.
inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  out.flush();
  ASSERT_TRUE(out.good()) << "cannot write '" << text << "' to " << path;
}

}  // namespace touchline::testing
