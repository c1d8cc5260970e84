// PPM/PGM reading and writing: a round trip, comments in the header, grey as RGB, and
// clear errors for what is not an 8-bit binary PPM.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "touchline/image/ppm.hpp"

namespace image = touchline::image;
using ::testing::HasSubstr;

namespace {
std::filesystem::path temp(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("ppm_test_" + std::to_string(::getpid()) + "_" + name);
}
std::string error_of(const std::filesystem::path& p) {
  try {
    (void)image::read_ppm(p);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Ppm, RoundTripsAndReadsCommentsAndGrey) {
  const std::vector<std::uint8_t> rgb = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 255, 0, 128, 9, 9, 9};
  const auto p = temp("a.ppm");
  ASSERT_EQ(image::write_ppm(p, rgb, 3, 2), "");
  const auto back = image::read_ppm(p);
  EXPECT_EQ(back.width, 3U);
  EXPECT_EQ(back.height, 2U);
  EXPECT_EQ(back.rgb, rgb);

  const auto c = temp("c.pgm");
  std::ofstream(c, std::ios::binary) << "P5\n# made by hand\n2 1 # two pixels\n255\n" << '\x10' << '\x20';
  const auto grey = image::read_ppm(c);
  EXPECT_EQ(grey.rgb, (std::vector<std::uint8_t>{16, 16, 16, 32, 32, 32}));
  std::filesystem::remove(p);
  std::filesystem::remove(c);
}

TEST(Ppm, BadFilesAreErrorsNamingThem) {
  const auto p = temp("bad.ppm");
  std::ofstream(p, std::ios::binary) << "P6\n4 4\n255\n" << std::string(10, 'x');
  EXPECT_THAT(error_of(p), HasSubstr(p.string() + ": truncated: 10 of 48 pixel bytes"));
  std::ofstream(p, std::ios::binary | std::ios::trunc) << "P6\n4 4\n65535\n";
  EXPECT_THAT(error_of(p), HasSubstr("maxval 65535"));
  std::ofstream(p, std::ios::binary | std::ios::trunc) << "\x89PNG";
  EXPECT_THAT(error_of(p), HasSubstr("not a binary PPM"));
  std::ofstream(p, std::ios::binary | std::ios::trunc) << "P6\nx 4\n255\n";
  EXPECT_THAT(error_of(p), HasSubstr("bad header"));
  // A header asking for 3 TB is refused before anything is allocated.
  std::ofstream(p, std::ios::binary | std::ios::trunc) << "P6\n1000000 1000000\n255\n";
  EXPECT_THAT(error_of(p), HasSubstr("1000000x1000000 is larger than 20000 pixels a side"));
  std::filesystem::remove(p);
  EXPECT_THAT(error_of(p), HasSubstr("cannot be read"));
  EXPECT_THAT(image::write_ppm(p, {1, 2}, 3, 2), HasSubstr("not width * height * 3"));
}
