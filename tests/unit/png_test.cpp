// The PNG writer: signature, chunks with correct CRCs, stored deflate blocks and Adler-32;
// deflated images read back to the same pixels.

#include <gtest/gtest.h>

#include <random>
#include <string>

#include "png_decode.hpp"
#include "touchline/image/png.hpp"

namespace image = touchline::image;

namespace {
std::uint32_t be32(const std::vector<std::uint8_t>& b, std::size_t at) {
  return (std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) | (std::uint32_t{b[at + 2]} << 8) | b[at + 3];
}
}  // namespace

TEST(Png, Crc32MatchesTheStandardCheckValue) {
  const std::string check = "123456789";
  EXPECT_EQ(image::crc32({reinterpret_cast<const std::uint8_t*>(check.data()), check.size()}), 0xCBF43926u);
}

TEST(Png, ATwoByTwoImageIsAValidFile) {
  const std::vector<std::uint8_t> rgb = {255, 0, 0, 0, 255, 0, 0, 0, 255, 10, 20, 30};
  const auto png = image::encode_png_rgb(rgb, 2, 2);
  ASSERT_GE(png.size(), 8u + 25u + 12u);
  EXPECT_EQ(std::vector<std::uint8_t>(png.begin(), png.begin() + 8),
            (std::vector<std::uint8_t>{0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A}));
  // IHDR: length 13, then width 2, height 2, depth 8, colour type 2; its CRC over type+data.
  EXPECT_EQ(be32(png, 8), 13u);
  EXPECT_EQ(std::string(png.begin() + 12, png.begin() + 16), "IHDR");
  EXPECT_EQ(be32(png, 16), 2u);
  EXPECT_EQ(be32(png, 20), 2u);
  EXPECT_EQ(png[24], 8);
  EXPECT_EQ(png[25], 2);
  EXPECT_EQ(be32(png, 29), image::crc32({png.data() + 12, 17}));
  // IDAT: zlib header, one final stored block of 2 * (1 + 6) bytes, the rows, Adler-32.
  const std::size_t idat = 33;
  EXPECT_EQ(std::string(png.begin() + static_cast<long>(idat) + 4, png.begin() + static_cast<long>(idat) + 8), "IDAT");
  const std::size_t z = idat + 8;
  EXPECT_EQ(png[z], 0x78);
  EXPECT_EQ(png[z + 1], 0x01);
  EXPECT_EQ(png[z + 2], 1);   // final, stored
  EXPECT_EQ(png[z + 3], 14);  // LEN
  EXPECT_EQ(png[z + 5], static_cast<std::uint8_t>(~14));
  EXPECT_EQ(png[z + 7], 0);   // row 0's filter byte
  EXPECT_EQ(png[z + 8], 255);
  std::uint32_t a = 1, b = 0;
  for (std::size_t i = 0; i < 14; ++i) {
    a = (a + png[z + 7 + i]) % 65521;
    b = (b + a) % 65521;
  }
  EXPECT_EQ(be32(png, z + 7 + 14), (b << 16) | a);
  EXPECT_EQ(std::string(png.end() - 8, png.end() - 4), "IEND");
}

TEST(Png, LargeImagesSpanSeveralStoredBlocks) {
  const std::vector<std::uint8_t> rgb(320 * 240 * 3, 7);
  const auto png = image::encode_png_rgb(rgb, 320, 240);
  // 240 rows of 961 bytes = 230,640 bytes: four blocks, each with a 5-byte header.
  const std::size_t idat_length = be32(png, 33);
  EXPECT_EQ(idat_length, 2u + 230640u + 4u * 5u + 4u);
}

TEST(Png, AWrongSizeIsRefused) {
  EXPECT_THROW(image::encode_png_rgb(std::vector<std::uint8_t>(5), 2, 2), std::invalid_argument);
}

namespace {
// Flat areas, lines and gradients, as a plot has, and a noisy band that no filter predicts.
std::vector<std::uint8_t> test_picture(std::uint32_t w, std::uint32_t h) {
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w) * h * 3);
  std::mt19937 noise(5);
  for (std::uint32_t y = 0; y < h; ++y) {
    for (std::uint32_t x = 0; x < w; ++x) {
      auto* p = &rgb[(static_cast<std::size_t>(y) * w + x) * 3];
      p[0] = static_cast<std::uint8_t>(x < w / 2 ? 140 : x * 255 / w);
      p[1] = static_cast<std::uint8_t>(y % 17 == 0 ? 255 : 195);
      p[2] = static_cast<std::uint8_t>(y > h - 8 ? noise() : (x + y) & 0xFF);
    }
  }
  return rgb;
}
}  // namespace

TEST(Png, DeflatedImagesDecodeToTheSamePixels) {
  for (const auto& [w, h] : {std::pair{1u, 1u}, {2u, 3u}, {97u, 41u}, {400u, 300u}}) {
    const auto rgb = test_picture(w, h);
    const auto png = image::encode_png_rgb(rgb, w, h, image::PngCompression::deflate);
    const auto decoded = touchline::testing::decode_png_rgb(png);
    ASSERT_EQ(decoded.error, "") << w << " x " << h;
    EXPECT_EQ(decoded.width, w);
    EXPECT_EQ(decoded.height, h);
    EXPECT_EQ(decoded.rgb, rgb) << w << " x " << h;
  }
}

TEST(Png, StoredImagesDecodeToTheSamePixelsToo) {
  const auto rgb = test_picture(97, 41);
  const auto decoded = touchline::testing::decode_png_rgb(image::encode_png_rgb(rgb, 97, 41));
  ASSERT_EQ(decoded.error, "");
  EXPECT_EQ(decoded.rgb, rgb);
}

TEST(Png, DeflateShrinksAPictureOfFlatColours) {
  const auto rgb = test_picture(400, 300);
  const auto stored = image::encode_png_rgb(rgb, 400, 300, image::PngCompression::stored);
  const auto deflated = image::encode_png_rgb(rgb, 400, 300, image::PngCompression::deflate);
  EXPECT_GT(stored.size(), 360'000u);
  EXPECT_LT(deflated.size(), stored.size() / 10);
}

TEST(Png, ADamagedChunkIsCaughtByItsCrc) {
  // The decoder the other tests trust must notice damage, or their checks mean nothing.
  auto png = image::encode_png_rgb(test_picture(20, 10), 20, 10, image::PngCompression::deflate);
  png[45] ^= 0x10;  // inside IDAT's data
  EXPECT_EQ(touchline::testing::decode_png_rgb(png).error, "bad CRC in chunk IDAT");
}
