#pragma once
// Reads back an 8-bit RGB PNG as the writer makes it, checking its structure on the way:
// the signature, each chunk's CRC, IHDR's fields, the zlib stream (inflated by zlib, which
// checks its Adler-32), and every scanline's filter type, undone as the PNG spec's 9.2
// says. For tests of the writer and of what is drawn with it.

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "touchline/image/png.hpp"

namespace touchline::testing {

struct DecodedPng {
  std::string error;  // empty when the file is well formed
  std::uint32_t width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // width * height * 3
  std::size_t idat_bytes = 0;     // compressed size
  std::array<std::uint8_t, 3> at(std::uint32_t x, std::uint32_t y) const {
    const std::size_t i = (static_cast<std::size_t>(y) * width + x) * 3;
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
};

inline DecodedPng decode_png_rgb(const std::vector<std::uint8_t>& png) {
  DecodedPng out;
  const auto be32 = [&](std::size_t at) {
    return (std::uint32_t{png[at]} << 24) | (std::uint32_t{png[at + 1]} << 16) | (std::uint32_t{png[at + 2]} << 8) |
           png[at + 3];
  };
  const std::vector<std::uint8_t> signature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (png.size() < 8 || !std::equal(signature.begin(), signature.end(), png.begin())) {
    out.error = "no PNG signature";
    return out;
  }
  std::vector<std::uint8_t> z;
  bool ended = false;
  for (std::size_t at = 8; at < png.size() && !ended;) {
    if (at + 12 > png.size()) {
      out.error = "truncated chunk at byte " + std::to_string(at);
      return out;
    }
    const std::uint32_t length = be32(at);
    if (at + 12 + length > png.size()) {
      out.error = "chunk longer than the file at byte " + std::to_string(at);
      return out;
    }
    const std::string type(png.begin() + static_cast<long>(at) + 4, png.begin() + static_cast<long>(at) + 8);
    const std::uint32_t crc = be32(at + 8 + length);
    if (crc != image::crc32({png.data() + at + 4, length + 4})) {
      out.error = "bad CRC in chunk " + type;
      return out;
    }
    const std::uint8_t* data = png.data() + at + 8;
    if (type == "IHDR") {
      out.width = be32(at + 8);
      out.height = be32(at + 12);
      if (length != 13 || data[8] != 8 || data[9] != 2 || data[10] != 0 || data[11] != 0 || data[12] != 0) {
        out.error = "IHDR is not 8-bit RGB, deflate, adaptive filtering, no interlace";
        return out;
      }
    } else if (type == "IDAT") {
      z.insert(z.end(), data, data + length);
    } else if (type == "IEND") {
      ended = true;
    }
    at += 12 + length;
  }
  if (!ended || out.width == 0 || out.height == 0) {
    out.error = "no IHDR or no IEND";
    return out;
  }
  out.idat_bytes = z.size();
  const std::size_t stride = static_cast<std::size_t>(out.width) * 3;
  std::vector<std::uint8_t> raw((stride + 1) * out.height);
  uLongf raw_size = static_cast<uLongf>(raw.size());
  if (uncompress(raw.data(), &raw_size, z.data(), static_cast<uLong>(z.size())) != Z_OK || raw_size != raw.size()) {
    out.error = "the zlib stream does not inflate to height * (1 + 3 * width) bytes";
    return out;
  }
  out.rgb.assign(stride * out.height, 0);
  for (std::uint32_t y = 0; y < out.height; ++y) {
    const std::uint8_t type = raw[y * (stride + 1)];
    const std::uint8_t* in = raw.data() + y * (stride + 1) + 1;
    std::uint8_t* row = out.rgb.data() + y * stride;
    const std::uint8_t* prior = y > 0 ? row - stride : nullptr;
    for (std::size_t i = 0; i < stride; ++i) {
      const int a = i >= 3 ? row[i - 3] : 0, b = prior ? prior[i] : 0, c = prior && i >= 3 ? prior[i - 3] : 0;
      int predicted = 0;
      switch (type) {
        case 0: break;
        case 1: predicted = a; break;
        case 2: predicted = b; break;
        case 3: predicted = (a + b) / 2; break;
        case 4: {
          const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
          predicted = pa <= pb && pa <= pc ? a : (pb <= pc ? b : c);
          break;
        }
        default:
          out.error = "unknown filter type " + std::to_string(type) + " in row " + std::to_string(y);
          return out;
      }
      row[i] = static_cast<std::uint8_t>(in[i] + predicted);
    }
  }
  return out;
}

inline DecodedPng decode_png_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    DecodedPng out;
    out.error = "cannot open " + path;
    return out;
  }
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return decode_png_rgb(bytes);
}

}  // namespace touchline::testing
