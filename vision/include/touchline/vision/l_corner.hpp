#pragma once
// L-shaped line corners (the ERSOW paper's field landmarks), found the classical way in a
// class image (a perspective camera's, or an omni camera's floor view, vision/omni_floor_view.hpp):
// the centre points of the white lines (the middle of each short white run along rows and
// along columns), lines through them by a Hough transform that takes its strongest line out
// of the votes before looking for the next (so each centre point belongs to one line), each
// line the union of its runs of points without a long gap, fitted to its points (total
// least squares), and for every two lines that cross at more than min_angle and both end at
// the crossing, an L corner at the crossing of their centre lines. A line that runs on
// through the crossing makes a T or an X, which is not reported, and so does a line that
// stops at the crossing while another on the same line goes on beyond it (a T whose bar
// has a gap at the junction, where a wide line leaves no run centres). Near the image's edge
// nothing is reported: a T whose bar leaves the view there cannot be told from an L.
// The paper's own path (an SSD detector through cv::dnn) is vision/ssd_detector.hpp.
// Every buffer (the centre points, the Hough accumulator, the lines) is allocated at
// construction: find() allocates nothing, so it can run in a control-loop task.

#include <array>
#include <cstdint>
#include <memory>
#include <span>

#include "touchline/hal/camera_model.hpp"
#include "touchline/vision/class_image.hpp"

namespace touchline::vision {

struct LCornerConfig {
  int max_run_px = 24;          // a white run longer than this is along a line, not across it
  int hough_threshold = 10;     // votes (centre points within half a pixel of the line, at 0.5 degree steps)
  int min_segment_px = 10;      // a run of points shorter than this along its line is no part of a line
  int max_gap_px = 6;           // a longer gap between points along a line ends a run
  int max_lines = 64;           // the Hough transform stops after this many lines
  double merge_angle_rad = 0.06;  // two segments on one line: this close in angle ...
  double merge_distance_px = 3.0; // ... and their points this close to the other's line
  double min_angle_rad = 0.3;     // the two arms of an L in the image (90 degrees on the floor, far less seen low)
  double end_tolerance_px = 20.0; // how near the crossing a line must end (a wide line leaves no centres near the junction)
  double min_arm_px = 8.0;        // each arm's extent from the crossing
  double min_separation_px = 15.0; // of two L corners nearer than this, the one with the longer arms
  double border_px = 20.0;        // nearer the image's edge a T whose bar leaves the view looks like an L: none reported
};

struct LCorner {
  hal::Pixel position{};             // the crossing of the two centre lines
  std::array<double, 2> arm_rad{};   // the arms' directions in the image (atan2(dv, du))
  std::array<double, 2> arm_px{};    // how far each arm's points reach from the crossing
};

class LCornerDetector {
 public:
  LCornerDetector(int width, int height, LCornerConfig config);
  ~LCornerDetector();
  LCornerDetector(const LCornerDetector&) = delete;
  LCornerDetector& operator=(const LCornerDetector&) = delete;

  // The L corners of `line_class` pixels in `image` (of the constructor's size), into `out`.
  std::size_t find(const ClassImage& image, ColourClass line_class, std::span<LCorner> out);

 private:
  struct Buffers;
  int width_, height_;
  LCornerConfig config_;
  std::unique_ptr<Buffers> buffers_;
};

}  // namespace touchline::vision
