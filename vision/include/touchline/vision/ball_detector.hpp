#pragma once
// The ball: the largest 8-connected blob of the ball's class in a (sampled, filtered)
// class image, its centre (the blob's centroid) and radius (of the disc of the blob's
// area), and where it is: the ray through the centre, through the pinhole model with its
// distortion (hal::unproject), turned by the head's pan and tilt, meets the plane of the
// ball's centre (its radius above the floor) at the ball. Bearing is from the robot's
// heading, left positive; distance is on the floor from the camera's foot. A second
// distance from the blob's size (f R / r) is given to cross-check.
//
// Set-up allocates (a visited map and a fill stack); detect() allocates nothing.

#include <cstdint>
#include <vector>

#include "touchline/hal/camera_model.hpp"
#include "touchline/vision/adaptive_sampling.hpp"
#include "touchline/vision/class_image.hpp"
#include "touchline/vision/colour_class.hpp"

namespace touchline::vision {

struct BallDetectorConfig {
  ColourClass ball_class = kUnknown;
  int min_pixels = 12;           // a smaller blob is noise, not a ball
  double ball_radius_m = 0.021;
  double camera_height_m = 0.3;  // of the optical centre above the floor
};

struct BallPercept {
  bool found = false;
  double u = 0.0, v = 0.0;  // centre, pixels
  double radius_px = 0.0;
  int pixels = 0;
  int blobs = 0;                   // blobs of the ball's class at least min_pixels big
  bool touches_edge = false;       // the blob is cut by the image's edge: centre and size biased
  bool on_floor = false;           // the ray meets the ball's plane ahead (bearing, distance valid)
  double bearing_rad = 0.0;
  double distance_m = 0.0;
  double distance_from_size_m = 0.0;
};

class BallDetector {
 public:
  BallDetector(int width, int height, BallDetectorConfig config);
  BallPercept detect(const ClassImage& img, const hal::CameraIntrinsics& k, double pan_rad, double tilt_rad);
  // The same on a sampled image, looking for blobs only in the blocks sampled whole.
  BallPercept detect(const ClassImage& img, const hal::CameraIntrinsics& k, double pan_rad, double tilt_rad,
                     const SampledBlocks& where);

 private:
  void check(const ClassImage& img);
  void blob_at(const ClassImage& img, int u0, int v0, BallPercept& best);
  void locate(const hal::CameraIntrinsics& k, double pan_rad, double tilt_rad, BallPercept& best) const;
  int width_, height_;
  BallDetectorConfig config_;
  std::vector<std::uint16_t> visited_;  // == stamp_: seen in this call (no clearing per frame)
  std::uint16_t stamp_ = 0;
  std::vector<std::int32_t> stack_;
};

}  // namespace touchline::vision
