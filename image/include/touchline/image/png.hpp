#pragma once
// Writes an 8-bit RGB image as a PNG file, for pictures people look at (`touchline render`,
// the run's plot). Two ways to fill the image data: deflate's stored blocks (no compression,
// cheap and exact, a 320 x 240 frame is 230 kB), or zlib's deflate with each row filtered
// by the predictor that suits it best (a 1200 x 800 plot of flat colours shrinks from 2.9 MB to tens of
// kB). Either way any viewer opens it.

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace touchline::image {

enum class PngCompression {
  stored,   // deflate's stored blocks, scanlines unfiltered
  // zlib at its best level; each scanline filtered by whichever of PNG's five filters
  // gives the smallest sum of absolute differences (the PNG spec's heuristic, 12.8).
  deflate,
};

// The PNG file's bytes for `rgb` (width * height * 3, row-major).
std::vector<std::uint8_t> encode_png_rgb(std::span<const std::uint8_t> rgb, std::uint32_t width, std::uint32_t height,
                                         PngCompression compression = PngCompression::stored);

// Writes it; returns an empty string on success, else what went wrong.
std::string write_png_rgb(const std::filesystem::path& path, std::span<const std::uint8_t> rgb, std::uint32_t width,
                          std::uint32_t height, PngCompression compression = PngCompression::stored);

// CRC-32 as PNG (and zlib's crc32) computes it; exposed for tests.
std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0);

}  // namespace touchline::image
