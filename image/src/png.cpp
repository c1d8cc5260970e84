#include "touchline/image/png.hpp"

#include <zlib.h>

#include <array>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

namespace touchline::image {

namespace {
const std::array<std::uint32_t, 256>& crc_table() {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t n = 0; n < 256; ++n) {
      std::uint32_t c = n;
      for (int k = 0; k < 8; ++k) c = (c & 1U) ? 0xEDB88320U ^ (c >> 1) : c >> 1;
      t[n] = c;
    }
    return t;
  }();
  return table;
}

void put32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<std::uint8_t>(v >> shift));
}

// A chunk: length, type, data, CRC over type and data.
void chunk(std::vector<std::uint8_t>& out, const char (&type)[5], const std::vector<std::uint8_t>& data) {
  put32(out, static_cast<std::uint32_t>(data.size()));
  const std::size_t crc_from = out.size();
  out.insert(out.end(), type, type + 4);
  out.insert(out.end(), data.begin(), data.end());
  put32(out, crc32(std::span<const std::uint8_t>(out).subspan(crc_from)));
}

// The Paeth predictor (PNG spec 9.4): of left, up and upper-left, the one nearest to
// left + up - upper-left.
std::uint8_t paeth(std::uint8_t a, std::uint8_t b, std::uint8_t c) {
  const int p = int{a} + int{b} - int{c};
  const int pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  if (pa <= pb && pa <= pc) return a;
  return pb <= pc ? b : c;
}

// Row `y` filtered by `type` (0 none, 1 sub, 2 up, 3 average, 4 Paeth; PNG spec 9.2) into
// `out`, 3 bytes a pixel; `prior` is the row above, zeros for the first.
void filter_row(int type, std::span<const std::uint8_t> row, std::span<const std::uint8_t> prior,
                std::span<std::uint8_t> out) {
  for (std::size_t i = 0; i < row.size(); ++i) {
    const std::uint8_t a = i >= 3 ? row[i - 3] : 0, b = prior[i], c = i >= 3 ? prior[i - 3] : 0;
    std::uint8_t predicted = 0;
    switch (type) {
      case 1: predicted = a; break;
      case 2: predicted = b; break;
      case 3: predicted = static_cast<std::uint8_t>((int{a} + int{b}) / 2); break;
      case 4: predicted = paeth(a, b, c); break;
      default: break;
    }
    out[i] = static_cast<std::uint8_t>(row[i] - predicted);
  }
}

// The scanlines, each led by the filter that gives the smallest sum of its bytes taken as
// signed (PNG spec 12.8), deflated by zlib at its best level.
std::vector<std::uint8_t> deflated_scanlines(std::span<const std::uint8_t> rgb, std::uint32_t width,
                                             std::uint32_t height) {
  const std::size_t stride = static_cast<std::size_t>(width) * 3;
  std::vector<std::uint8_t> filtered;
  filtered.reserve((stride + 1) * height);
  const std::vector<std::uint8_t> zeros(stride, 0);
  std::vector<std::uint8_t> candidate(stride), best(stride);
  for (std::uint32_t y = 0; y < height; ++y) {
    const auto row = rgb.subspan(y * stride, stride);
    const auto prior = y == 0 ? std::span<const std::uint8_t>(zeros) : rgb.subspan((y - 1) * stride, stride);
    int best_type = 0;
    std::uint64_t best_cost = UINT64_MAX;
    for (int type = 0; type <= 4; ++type) {
      filter_row(type, row, prior, candidate);
      std::uint64_t cost = 0;
      for (std::uint8_t v : candidate) cost += static_cast<std::uint64_t>(std::abs(static_cast<std::int8_t>(v)));
      if (cost < best_cost) {
        best_cost = cost;
        best_type = type;
        best.swap(candidate);
      }
    }
    filtered.push_back(static_cast<std::uint8_t>(best_type));
    filtered.insert(filtered.end(), best.begin(), best.end());
  }
  uLongf size = compressBound(static_cast<uLong>(filtered.size()));
  std::vector<std::uint8_t> z(size);
  if (compress2(z.data(), &size, filtered.data(), static_cast<uLong>(filtered.size()), Z_BEST_COMPRESSION) != Z_OK) {
    throw std::runtime_error("png: zlib could not compress the image");  // only when out of memory
  }
  z.resize(size);
  return z;
}

// The scanlines unfiltered (type 0) in a zlib stream of stored blocks, with its Adler-32.
std::vector<std::uint8_t> stored_scanlines(std::span<const std::uint8_t> rgb, std::uint32_t width,
                                           std::uint32_t height) {
  std::vector<std::uint8_t> raw;
  raw.reserve((static_cast<std::size_t>(width) * 3 + 1) * height);
  for (std::uint32_t y = 0; y < height; ++y) {
    raw.push_back(0);
    const auto row = rgb.subspan(static_cast<std::size_t>(y) * width * 3, static_cast<std::size_t>(width) * 3);
    raw.insert(raw.end(), row.begin(), row.end());
  }
  std::vector<std::uint8_t> z = {0x78, 0x01};  // deflate, 32 K window, no dictionary
  for (std::size_t at = 0; at < raw.size() || raw.empty(); at += 65535) {
    const std::size_t n = std::min<std::size_t>(65535, raw.size() - at);
    const bool last = at + n >= raw.size();
    z.push_back(last ? 1 : 0);
    z.push_back(static_cast<std::uint8_t>(n & 0xFF));
    z.push_back(static_cast<std::uint8_t>(n >> 8));
    z.push_back(static_cast<std::uint8_t>(~n & 0xFF));
    z.push_back(static_cast<std::uint8_t>((~n >> 8) & 0xFF));
    z.insert(z.end(), raw.begin() + static_cast<std::ptrdiff_t>(at), raw.begin() + static_cast<std::ptrdiff_t>(at + n));
    if (raw.empty()) break;
  }
  std::uint32_t a = 1, b = 0;  // Adler-32 of the uncompressed data
  for (std::uint8_t v : raw) {
    a = (a + v) % 65521U;
    b = (b + a) % 65521U;
  }
  put32(z, (b << 16) | a);
  return z;
}
}  // namespace

std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc) {
  crc = ~crc;
  for (std::uint8_t b : bytes) crc = crc_table()[(crc ^ b) & 0xFFU] ^ (crc >> 8);
  return ~crc;
}

std::vector<std::uint8_t> encode_png_rgb(std::span<const std::uint8_t> rgb, std::uint32_t width, std::uint32_t height,
                                         PngCompression compression) {
  if (rgb.size() != static_cast<std::size_t>(width) * height * 3) {
    throw std::invalid_argument("png: the pixel buffer does not hold width * height RGB pixels");
  }
  std::vector<std::uint8_t> out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::vector<std::uint8_t> ihdr;
  put32(ihdr, width);
  put32(ihdr, height);
  ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});  // 8 bits, RGB, deflate, adaptive filters, no interlace
  chunk(out, "IHDR", ihdr);

  const auto z = compression == PngCompression::deflate ? deflated_scanlines(rgb, width, height)
                                                         : stored_scanlines(rgb, width, height);
  chunk(out, "IDAT", z);
  chunk(out, "IEND", {});
  return out;
}

std::string write_png_rgb(const std::filesystem::path& path, std::span<const std::uint8_t> rgb, std::uint32_t width,
                          std::uint32_t height, PngCompression compression) {
  const auto bytes = encode_png_rgb(rgb, width, height, compression);
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) return "cannot write " + path.string();
  return {};
}

}  // namespace touchline::image
