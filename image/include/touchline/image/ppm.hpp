#pragma once
// Binary PPM (P6, 8-bit RGB) and PGM (P5, 8-bit grey) files: the picture format the
// colour-training tool reads (touchline has no PNG decoder), a few lines each way. Comments
// (# to the end of the line) in the header are allowed; maxval must be 255.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace touchline::image {

struct RgbImage {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::vector<std::uint8_t> rgb;  // width * height * 3, row-major
};

// Reads a P6 file, or a P5 file as grey RGB. Throws std::runtime_error naming the file and
// what is wrong (not a PPM, maxval, larger than 20000 pixels a side, truncated pixels).
RgbImage read_ppm(const std::filesystem::path& path);

// Writes a P6 file; returns an empty string on success, else what went wrong.
std::string write_ppm(const std::filesystem::path& path, const std::vector<std::uint8_t>& rgb, std::uint32_t width,
                      std::uint32_t height);

}  // namespace touchline::image
