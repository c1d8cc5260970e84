#pragma once
// The inverse of the lens model for feature points (the Ball Blaster report's approach,
// section 4.2: a lookup table, not an undistorted copy of every frame). At set-up, for a
// grid of pixels every `step_px` over the image (one node past each edge), the undistorted
// normalised ray (x', y') through it, found by Newton's method on the full OpenCV model
// (hal::distort) and checked by reprojection; per feature point, a bilinear lookup.
//
// Lookups do not allocate and cost a few multiplications. Accuracy depends on the step and
// the distortion's curvature: the test measures it against cv::undistortPoints (a 640x480
// webcam-like lens, k1 = -0.28, step 4: under 0.05 px).

#include <array>
#include <optional>
#include <vector>

#include "touchline/hal/camera_model.hpp"

namespace touchline::vision {

class UndistortTable {
 public:
  // Throws std::invalid_argument for a camera without a size or focal length, a step
  // below 1, or a lens whose model cannot be inverted at some node (distortion so strong
  // that the model folds back inside the image); the message names the pixel.
  explicit UndistortTable(const hal::CameraIntrinsics& camera, int step_px = 4);

  // The ray (x', y', 1) through a distorted pixel, as (x', y'); nullopt outside the image
  // (beyond half a pixel past its edge pixels' centres).
  std::optional<std::array<double, 2>> ray(const hal::Pixel& pixel) const;

  const hal::CameraIntrinsics& camera() const { return camera_; }
  int step_px() const { return step_; }
  std::size_t nodes() const { return table_.size(); }

 private:
  hal::CameraIntrinsics camera_;
  int step_;
  int columns_;  // nodes across
  int rows_;
  std::vector<std::array<float, 2>> table_;  // row-major, node (i, j) at pixel (i step, j step)
};

}  // namespace touchline::vision
