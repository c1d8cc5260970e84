#pragma once
// Colour classification through a lookup table (Ball Blaster 4.3): 32 x 32 x 32 cells
// indexed by a pixel's YUV colour, Y >> 3, U >> 3, V >> 3, one ColourClass per cell, so
// a YUYV frame is classified where it lies, one load per pixel, without converting it.
//
// A table is built at set-up time, either
//  - from boxes in H and S of HSI (the AVBSLS paper: hue and saturation only, to drop
//    brightness; an optional intensity band separates white, grey and black, which H and
//    S cannot), each cell judged by its centre colour converted YUV -> RGB -> HSI; or
//  - by training: the labelled pixels of each class fit one Gaussian mixture in YUV by EM
//    (OpenCV's cv::ml::EM), and each cell gets the class of maximum posterior, with priors
//    that can be tuned (the report lowered the ball's to cut false positives); a cell whose
//    best posterior is below a threshold, or that no class explains better than the
//    uniform background density, stays unknown.
//
// File format (version 1): a text header, then the cells as raw bytes.
//   touchline-colour-table 1\n
//   classes <n> <name of class 1> ... <name of class n>\n   (the names of field colours)
//   cells 32768\n
//   <32768 bytes: cell (y, u, v) at index y * 1024 + u * 32 + v; 0 unknown, k class k>
// Class numbers in the file are its own (1..n in the order named); loading maps them to
// this program's ColourClass by name, so a table survives a change of the colour list.

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "touchline/vision/class_image.hpp"
#include "touchline/vision/colour_class.hpp"
#include "touchline/vision/yuyv.hpp"

namespace touchline::vision {

inline constexpr int kTableSide = 32;
inline constexpr std::size_t kTableCells = 32768;

constexpr std::size_t table_index(std::uint8_t y, std::uint8_t u, std::uint8_t v) {
  return (static_cast<std::size_t>(y >> 3) << 10) | (static_cast<std::size_t>(u >> 3) << 5) |
         static_cast<std::size_t>(v >> 3);
}
// The colour at the centre of a cell.
Yuv table_cell_centre(std::size_t index);

// One class as a box in hue (degrees; h_min > h_max wraps through 0, as red does) and
// saturation, optionally within an intensity band. The first box that holds a cell wins.
struct HsBox {
  ColourClass cls = kUnknown;
  double h_min_deg = 0.0, h_max_deg = 360.0;
  double s_min = 0.0, s_max = 1.0;
  double i_min = 0.0, i_max = 1.0;
};

struct LabelledPixel {
  Yuv colour;
  ColourClass cls = kUnknown;
};

struct TrainOptions {
  int components = 2;                             // Gaussians per class, unless set below
  std::array<int, kMaxClasses> class_components{};  // 0: `components`
  // Each class's prior is its share of the training pixels times this factor (0: 1),
  // then all are normalised.
  std::array<double, kMaxClasses> prior_scale{};
  double min_posterior = 0.5;   // below: the cell stays unknown
  // The share of the prior mass given to "none of them", whose density is uniform over
  // the YUV cube: a colour far from every class stays unknown.
  double background_prior = 0.05;
  std::size_t max_pixels_per_class = 4000;  // EM is slow; a class's pixels are subsampled
  std::uint64_t seed = 1;
};

class ColourTable {
 public:
  ColourTable() { cells_.fill(kUnknown); }

  static ColourTable from_hs_boxes(std::span<const HsBox> boxes);
  // Throws std::invalid_argument when a class has fewer pixels than it has components
  // (times four), or EM fails for one.
  static ColourTable train(std::span<const LabelledPixel> pixels, const TrainOptions& options);

  ColourClass classify(Yuv c) const { return cells_[table_index(c.y, c.u, c.v)]; }
  ColourClass cell(std::size_t index) const { return cells_[index]; }
  void set_cell(std::size_t index, ColourClass c) { cells_[index] = c; }
  const std::array<ColourClass, kTableCells>& cells() const { return cells_; }

  // Every pixel of `frame` into `out`, which must have the frame's size (else
  // std::invalid_argument). Allocates nothing.
  void classify(const YuyvView& frame, ClassImage& out) const;

  // Throws std::runtime_error naming the file: it cannot be written / read, is not a
  // colour table, has another version, names an unknown colour, or is truncated.
  void save(const std::filesystem::path& file) const;
  static ColourTable load(const std::filesystem::path& file);

 private:
  std::array<ColourClass, kTableCells> cells_{};
};

}  // namespace touchline::vision
