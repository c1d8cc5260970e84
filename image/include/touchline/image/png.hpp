#pragma once
// Writes an 8-bit RGB image as a PNG file, uncompressed (deflate's stored blocks), so that
// no compression library is needed and any viewer opens it. For pictures people look at
// (`touchline render`), not for storage: a 320 x 240 frame is 230 kB.

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace touchline::image {

// The PNG file's bytes for `rgb` (width * height * 3, row-major).
std::vector<std::uint8_t> encode_png_rgb(std::span<const std::uint8_t> rgb, std::uint32_t width, std::uint32_t height);

// Writes it; returns an empty string on success, else what went wrong.
std::string write_png_rgb(const std::filesystem::path& path, std::span<const std::uint8_t> rgb, std::uint32_t width,
                          std::uint32_t height);

// CRC-32 as PNG (and zlib's crc32) computes it; exposed for tests.
std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0);

}  // namespace touchline::image
