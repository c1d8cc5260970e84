#pragma once
// The landmark pole of the AVBSLS paper (section 3.2): a pole of stacked coloured
// segments (the RoboCup 2009 kid-size poles: yellow-blue-yellow and blue-yellow-blue),
// found in a class image, its five feature points, its horizontal and vertical lengths
// F_H and F_V in pixels, and the paper's completeness check (section 4.2: a pole closer
// than 32 pixels to the frame's left or right edge is incomplete).
//
// How it is found: each column is cut into runs of the pole's colours; a column belongs
// to the pole when, top to bottom, it holds one run of each segment's colour in the
// pole's order (top segment first), each run at least min_run_px long and the runs at
// most max_gap_px apart. The widest group of adjacent such columns is the pole. Then, in
// each row of that group's box, the pole's left and right boundaries (half a pixel
// outside the first and last pole pixel); a straight line fitted through each side over
// the rows away from the curved end caps gives the sides, so the lengths are sub-pixel.
//
// On a YUYV frame (the overload that takes the frame as well) each row's boundaries are
// then refined with luma: a YUYV pair shares one chroma sample, so a pair straddling a
// side has a mixed colour and the class boundary is quantised to pixel pairs (each side
// can move in by a pixel, F_H up to 2.4 px short); luma is per pixel. Near each class
// boundary (luma_search_px either way) the largest step in luma between two neighbouring
// pixels is the side, placed to a fraction of a pixel by the centroid of that step and
// its two neighbours. A step smaller than min_luma_step levels (a pole colour about as bright
// as what is behind it) leaves the class boundary in place.
//
// The five feature points (the paper's Fig. 4, lost in extraction; this is the reading
// used here): the top boundary is half a pixel above the pole's first row, the bottom
// half a pixel below its last row;
//   (X1, Y1) upper left  = left side at the top,     (X2, Y2) upper right = right side at the top,
//   (X3, Y3) lower left  = left side at the bottom,  (X4, Y4) lower right = right side at the bottom,
//   (XC, YC) the centre  = the mean of the four.
// F_H = ((X2 - X1) + (X4 - X3)) / 2 (the width at mid-height, since the sides are straight)
// F_V = ((Y3 - Y1) + (Y4 - Y2)) / 2.
//
// Per frame the detector does not allocate: its per-column and per-row buffers are sized
// at construction for the frame's width and height.

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "touchline/field/field.hpp"
#include "touchline/vision/class_image.hpp"
#include "touchline/vision/colour_class.hpp"
#include "touchline/vision/yuyv.hpp"

namespace touchline::vision {

struct PoleDetectorConfig {
  int min_run_px = 2;            // shorter runs of a pole colour are noise
  int max_gap_px = 2;            // between two segments' runs in a column
  int min_columns = 2;           // a pole narrower than this is not reported
  int edge_margin_px = 32;       // AVBSLS 4.2: closer to the left or right edge is incomplete
  int vertical_margin_px = 1;    // touching the top or bottom row: cut off, incomplete
  double cap_fraction = 0.15;    // rows at each end left out of the side fit (curved caps)
  // The luma refinement (YUYV overload only). The class boundary is at most a pixel off,
  // so two pixels each way; 8 levels is 5 times the sim camera's noise on a luma step
  // (2 levels per RGB channel give 1.15 in Y, 1.6 on a difference of two pixels).
  int luma_search_px = 2;        // steps looked at on each side of the class boundary
  int min_luma_step = 8;         // smaller luma steps are noise: keep the class boundary
};

struct FeaturePoint {
  double x = 0.0;
  double y = 0.0;
};

struct PoleObservation {
  bool found = false;
  // Clear of every margin: the five points, F_H and F_V are measured. A pole within the
  // 32-pixel margin of the left or right edge is measured not at all (only its box is
  // reported); one cut by the top or bottom of the frame only by F_H (the paper's near
  // mode, where F_V is lost to the frame and F_H gives the distance), from its visible rows.
  bool complete = false;
  bool f_h_measured = false;
  bool f_v_measured = false;
  int box_u0 = 0, box_u1 = -1, box_v0 = 0, box_v1 = -1;  // pixels of the pole, inclusive
  std::array<FeaturePoint, 4> corners{};  // upper left, upper right, lower left, lower right
  FeaturePoint centre{};
  double f_h = 0.0;  // pixels; 0 when not measured
  double f_v = 0.0;
  // Of the box's row sides (two per row), how many the luma step placed (YUYV overload);
  // the others kept the class boundary.
  int luma_sides = 0;
};

class PoleDetector {
 public:
  // `segments`: the pole's colour classes, bottom to top (as field::Pole lists them).
  // Throws std::invalid_argument for an empty list, a list with unknown classes, a frame
  // size that is not positive, or a configuration out of range.
  PoleDetector(std::span<const ColourClass> segments, int width, int height, PoleDetectorConfig config = {});
  // The classes of a field's pole, by its segments' colour names; throws
  // std::invalid_argument naming the pole and the colour a class does not exist for.
  static std::vector<ColourClass> segment_classes(const field::Pole& pole);

  // Looks for the pole in `image` (which must be width x height; otherwise nothing is
  // found). Does not allocate.
  PoleObservation detect(const ClassImage& image);
  // The same, with each row's sides refined by the luma of `frame`, the YUYV frame
  // `image` was classified from (both must be width x height; otherwise nothing is
  // found). Does not allocate.
  PoleObservation detect(const ClassImage& image, const YuyvView& frame);

 private:
  struct ColumnHit {
    int top = -1;     // first row of the pole in this column; -1 when the column has none
    int bottom = -1;  // last row
  };
  ColumnHit scan_column(const ClassImage& image, int u) const;
  PoleObservation find(const ClassImage& image, const YuyvView* frame);
  // The side near the step between pixels `step` and `step + 1` of a luma row, from the
  // steps within [lo, hi]; NaN when no step there is big enough.
  double luma_side(const std::uint8_t* row, int step, int lo, int hi) const;
  bool is_pole_class(ColourClass c) const { return member_[c] != 0; }

  std::vector<ColourClass> top_to_bottom_;
  std::array<std::uint8_t, 256> member_{};
  int width_;
  int height_;
  PoleDetectorConfig config_;
  std::vector<ColumnHit> columns_;  // one per column
  std::vector<double> left_, right_;  // per row of the box: boundaries, or NaN
};

}  // namespace touchline::vision
