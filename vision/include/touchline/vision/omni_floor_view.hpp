#pragma once
// The floor around the robot as an omnidirectional camera sees it, resampled onto a metric
// grid (a bird's-eye view): each cell of the grid is the floor point at its centre, looked
// up in the mirror's image through the camera's model, once at set-up. Per frame, each
// cell's pixel is classified through the colour table, so the result is a class image of
// the floor in which the field's lines are straight and a corner's position is its place
// on the floor: the classical L-corner detector (vision/l_corner.hpp) runs on it as it
// does on a perspective camera's image, and a corner's cell is its position in metres.
// This is where the ERSOW paper's omnidirectional L corners (paper 001) come from here;
// its pixel radius to distance regression (eq. 3) is not needed on this path, since the
// mirror model (hal::OmniIntrinsics) already maps radius to distance.
//
// The grid: `cells` x `cells`, `cell_m` on a side, centred on the camera's foot; the
// robot's heading is up the grid (row 0 is farthest ahead), its left is the grid's left.
// A cell whose floor point the mirror does not show (inside the camera's own reflection,
// beyond the horizon or the rim) is unknown. The camera's frame is the renderer's
// (mocks::omni_camera_pose): z down the mirror's axis, the image's up the robot's heading,
// the image's right the robot's left (a mirror reverses).
//
// Set-up allocates the cell-to-pixel table; classify() allocates nothing.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "touchline/hal/camera_model.hpp"
#include "touchline/vision/class_image.hpp"
#include "touchline/vision/colour_table.hpp"
#include "touchline/vision/yuyv.hpp"

namespace touchline::vision {

struct OmniFloorViewConfig {
  int cells = 300;      // across and down
  double cell_m = 0.02;  // a side
};

class OmniFloorView {
 public:
  // `viewpoint_height_m`: the mirror's effective viewpoint above the floor. Throws
  // std::invalid_argument for a grid that is empty or too large (over 4096 cells a side),
  // a cell that is not positive, or a height that is not positive.
  OmniFloorView(const hal::OmniIntrinsics& camera, double viewpoint_height_m, OmniFloorViewConfig config = {});

  int cells() const { return config_.cells; }
  double cell_m() const { return config_.cell_m; }
  // How many cells the mirror shows.
  std::size_t visible_cells() const { return visible_; }

  // Classifies `frame` (of the camera's size) into `out` (cells x cells); a frame of
  // another size leaves `out` unknown and returns false. Allocates nothing.
  bool classify(const YuyvView& frame, const ColourTable& table, ClassImage& out) const;

  // The floor point of a position in the grid (column, row; fractional), in the robot's
  // frame from the camera's foot: x ahead, y left, metres.
  std::array<double, 2> floor_point(double column, double row) const;
  // The grid position of a floor point; nullopt outside the grid.
  std::optional<std::array<double, 2>> grid_position(double x_m, double y_m) const;
  // The omni image's pixel that shows a floor point (x ahead, y left, from the camera's
  // foot); nullopt where the mirror does not show it.
  std::optional<hal::Pixel> image_pixel(double x_m, double y_m) const;

 private:
  hal::OmniIntrinsics camera_;
  double height_m_;
  OmniFloorViewConfig config_;
  std::vector<std::int32_t> pixel_;  // per cell: v * width + u in the omni image, or -1
  std::size_t visible_ = 0;
};

}  // namespace touchline::vision
