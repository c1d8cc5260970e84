#pragma once
// The ERSOW robot's L-corner stage on its omnidirectional camera (paper 001, sec. II.C-D):
// each frame classified onto a floor view (vision/omni_floor_view.hpp) through the board's
// colour table, the L corners of the white lines found there (vision/l_corner.hpp), and each
// corner given back as the paper's measurement: its pixel in the omni image, its radius from
// the mirror centre (eq. 1) and its bearing (eq. 2).
//
// Why a floor view and not the omni image itself: the paper's SSD network finds the corners
// in the mirror image directly, but a classical line finder cannot (the mirror bends the
// field's straight lines into curves, ever more so farther out); on the floor view they are
// straight and the L-corner detector is the one the head camera uses. The floor view needs
// the mirror model only to resample; the corner's pixel is mapped back through the same
// model, so the distance stays the paper's to compute (eq. 3: the linear regression, or a
// better fit), from the radius, as on the paper's robot.
//
// Set-up allocates every buffer; process() allocates nothing (a control-loop task's stage).

#include <array>
#include <cstddef>
#include <cstdint>

#include "touchline/hal/camera.hpp"
#include "touchline/hal/camera_model.hpp"
#include "touchline/hal/time.hpp"
#include "touchline/vision/class_image.hpp"
#include "touchline/vision/colour_table.hpp"
#include "touchline/vision/l_corner.hpp"
#include "touchline/vision/omni_floor_view.hpp"

namespace touchline::vision {

// One L corner as the omni camera saw it.
struct OmniCorner {
  hal::Pixel pixel{};         // in the omni image
  double radius_px = 0.0;     // eq. 1: from the mirror centre
  double bearing_rad = 0.0;   // eq. 2, in the robot's frame: counter-clockwise from its heading
  std::array<double, 2> floor_m{};   // where the floor view put it: x ahead, y left of the camera's foot
  std::array<double, 2> arm_rad{};   // its arms' directions on the floor, robot frame
};

// A frame's corners: fixed size, published on a channel as it is.
struct OmniPercepts {
  static constexpr std::size_t kMaxCorners = 8;
  std::uint64_t sequence = 0;       // the camera's frame counter
  hal::Timestamp capture_time{};
  bool processed = false;           // false: a frame of another size or format (counted)
  std::size_t corner_count = 0;
  std::array<OmniCorner, kMaxCorners> corners{};
};

struct OmniLCornerConfig {
  OmniFloorViewConfig floor{};   // 300 x 300 cells of 2 cm: 3 m either way
  LCornerConfig corners{};
};

class OmniLCornerStage {
 public:
  // Throws std::invalid_argument for a floor view or detector that cannot be built.
  OmniLCornerStage(const hal::OmniIntrinsics& camera, double viewpoint_height_m, ColourTable table,
                   ColourClass line_class, OmniLCornerConfig config = {});

  // The corners of a YUYV frame of the camera's size into `out` (stamped with the frame's
  // sequence and capture time). Allocates nothing.
  void process(const hal::FrameView& frame, OmniPercepts& out);

  const OmniFloorView& floor_view() const { return view_; }
  const ClassImage& floor_classes() const { return floor_; }  // the last frame's
  std::uint64_t frames() const { return frames_; }
  std::uint64_t unreadable_frames() const { return unreadable_; }

 private:
  hal::OmniIntrinsics camera_;
  OmniFloorView view_;
  ColourTable table_;
  ColourClass line_class_;
  ClassImage floor_;
  LCornerDetector detector_;
  std::array<LCorner, 16> found_{};
  std::uint64_t frames_ = 0, unreadable_ = 0;
};

}  // namespace touchline::vision
