#include "touchline/image/ppm.hpp"

#include <cctype>
#include <fstream>
#include <stdexcept>

namespace touchline::image {

namespace {

// The next header number, skipping white space and comments; -1 when there is none.
long header_number(std::istream& in) {
  int c = in.get();
  while (c != EOF) {
    if (c == '#') {
      while (c != EOF && c != '\n') c = in.get();
    } else if (!std::isspace(c)) {
      break;
    }
    c = in.get();
  }
  if (c == EOF || !std::isdigit(c)) return -1;
  long v = 0;
  while (c != EOF && std::isdigit(c)) {
    v = v * 10 + (c - '0');
    if (v > 1000000) return -1;
    c = in.get();
  }
  // One white space character ends the header's last number; the pixels follow it.
  return v;
}

constexpr long kMaxSide = 20000;

[[noreturn]] void bad(const std::filesystem::path& path, const std::string& what) {
  throw std::runtime_error(path.string() + ": " + what);
}

}  // namespace

RgbImage read_ppm(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) bad(path, "cannot be read");
  char magic[2] = {0, 0};
  in.read(magic, 2);
  const bool grey = magic[0] == 'P' && magic[1] == '5';
  if (!(magic[0] == 'P' && (magic[1] == '6' || grey))) bad(path, "not a binary PPM or PGM (expected P6 or P5)");
  const long w = header_number(in), h = header_number(in), maxval = header_number(in);
  if (w <= 0 || h <= 0) bad(path, "a bad header: expected a width and a height above 0");
  // A header is outside input: it must not make the reader allocate gigabytes.
  if (w > kMaxSide || h > kMaxSide) {
    bad(path, std::to_string(w) + "x" + std::to_string(h) + " is larger than " + std::to_string(kMaxSide) +
                  " pixels a side");
  }
  if (maxval != 255) bad(path, "maxval " + std::to_string(maxval) + ", only 8-bit images (255) are read");
  RgbImage img;
  img.width = static_cast<std::uint32_t>(w);
  img.height = static_cast<std::uint32_t>(h);
  const std::size_t pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  const std::size_t bytes = grey ? pixels : pixels * 3;
  std::vector<std::uint8_t> raw(bytes);
  in.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(bytes));
  if (static_cast<std::size_t>(in.gcount()) != bytes) {
    bad(path, "truncated: " + std::to_string(in.gcount()) + " of " + std::to_string(bytes) + " pixel bytes");
  }
  if (!grey) {
    img.rgb = std::move(raw);
  } else {
    img.rgb.resize(pixels * 3);
    for (std::size_t i = 0; i < pixels; ++i) img.rgb[3 * i] = img.rgb[3 * i + 1] = img.rgb[3 * i + 2] = raw[i];
  }
  return img;
}

std::string write_ppm(const std::filesystem::path& path, const std::vector<std::uint8_t>& rgb, std::uint32_t width,
                      std::uint32_t height) {
  if (rgb.size() != static_cast<std::size_t>(width) * height * 3) return "the image is not width * height * 3 bytes";
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return path.string() + ": cannot be written";
  out << "P6\n" << width << ' ' << height << "\n255\n";
  out.write(reinterpret_cast<const char*>(rgb.data()), static_cast<std::streamsize>(rgb.size()));
  out.close();
  if (!out) return path.string() + ": writing failed";
  return "";
}

}  // namespace touchline::image
