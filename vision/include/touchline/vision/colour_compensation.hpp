#pragma once
// Per-frame colour compensation (Ball Blaster 4.1, eqs 1-3): a black and white reference
// sits at a known place in the image (the report's card below the camera); each frame, a
// few pixels of each region tell how black (B) and white (W) look in this frame, and every
// colour is mapped channel by channel
//
//   c' = black_level + (white_level - black_level) (c - B_c) / (W_c - B_c),  c in r, g, b
//
// saturated to 0..255 (the report's equations have black_level 0 and white_level 255, the
// defaults; a reference whose printed colours are not pure black and white sets its own).
// A frame whose reference spans less than `min_range` levels in any channel is rejected
// (4.1.1: noise then dominates, the report's "blue patches"; take another frame).
//
// The frame is not rewritten: the correction is folded into the lookup table. compensate()
// fills a table whose cell for an observed colour holds the base table's class of that
// colour corrected, so classifying the raw frame through it gives the corrected answer.
// A rebuild visits the 32768 cells, eight colours each where a class is near enough to
// matter (see docs/vision.md for its cost), and is done only when the reference moved by
// more than `retable_tolerance` levels since the last table; between rebuilds a frame
// costs the reading of the reference.

#include <array>
#include <cstdint>

#include "touchline/vision/colour_table.hpp"
#include "touchline/vision/yuyv.hpp"

namespace touchline::vision {

struct ImageRect {
  int u = 0, v = 0, width = 0, height = 0;
};

struct CompensationConfig {
  ImageRect black;  // regions of the image that show the reference's black and white
  ImageRect white;
  int sample_step = 2;          // every n-th pixel of a region, in both directions
  double min_range = 40.0;      // levels of W - B per channel, below which a frame is rejected
  double black_level = 0.0;     // what the reference's black and white are, in RGB levels
  double white_level = 255.0;
  double retable_tolerance = 2.0;
};

enum class CompensationStatus : std::uint8_t { accepted, low_range, bad_region };

struct ReferenceReading {
  CompensationStatus status = CompensationStatus::bad_region;
  std::array<double, 3> black{};  // mean r, g, b of the black region
  std::array<double, 3> white{};
  int low_channel = -1;           // low_range: 0 r, 1 g, 2 b
  double range() const;           // the smallest W - B over the channels
};

// The means of the reference regions in this frame, and whether the frame is usable.
// bad_region when a region is empty or leaves the frame. Allocates nothing.
ReferenceReading read_reference(const YuyvView& frame, const CompensationConfig& config);

// The corrected colour of one observed colour (eqs 1-3 in RGB, back to YUV).
Yuv compensate(Yuv observed, const ReferenceReading& reading, const CompensationConfig& config);

// Keeps a compensated table up to date frame by frame. update() returns false for a
// rejected frame (the table stays as it was). Allocates nothing.
class CompensatedTable {
 public:
  // Set-up: measures how far each cell of `base` is from its nearest named cell.
  CompensatedTable(const ColourTable& base, CompensationConfig config);
  bool update(const YuyvView& frame);
  const ColourTable& table() const { return table_; }
  const ReferenceReading& last_reading() const { return reading_; }
  bool ready() const { return built_; }
  std::uint64_t rebuilds() const { return rebuilds_; }

 private:
  void rebuild();
  const ColourTable* base_;
  CompensationConfig config_;
  ColourTable table_;
  std::array<std::array<std::uint8_t, 256>, 3> curve_{};  // eqs 1-3 for r, g, b
  // Per base cell, its distance in cells (the largest of the three axes) to the nearest
  // cell that names a class, at most 255: a rebuild skips the eight colours of a cell
  // whose centre lands farther from any class than the correction can spread them.
  std::array<std::uint8_t, kTableCells> reach_{};
  ReferenceReading reading_;
  ReferenceReading built_from_;
  bool built_ = false;
  std::uint64_t rebuilds_ = 0;
};

}  // namespace touchline::vision
