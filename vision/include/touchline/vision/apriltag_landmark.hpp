#pragma once
// AprilTags (tag36h11, libapriltag 3.3) as a second kind of coded landmark: the tag's id
// and its four corners from the detector, and its pose in the camera frame from those
// corners through the camera's intrinsics and its k1, k2, p1, p2, k3 (cv::solvePnP with IPPE_SQUARE, the solver made
// for a square of known size, then refined by Levenberg-Marquardt). Unlike a QR landmark a
// tag carries only its id: its place in the world comes from a map (not part of this file).
// The luma plane is copied once per frame into a buffer allocated at construction (the
// detector needs contiguous bytes; YUYV's Y bytes are two apart). libapriltag allocates
// while it detects: this runs on the camera's own thread, not in a tick.

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "touchline/hal/camera.hpp"
#include "touchline/hal/camera_model.hpp"
#include "touchline/hal/geometry.hpp"

namespace touchline::vision {

struct AprilTagConfig {
  double tag_size_m = 0.16;  // the side of the black square (the tag's outer black border)
  float decimate = 1.0f;     // quad_decimate: 2 is faster and loses small tags
  int threads = 1;
  int max_hamming = 0;       // bits corrected; more finds damaged tags and makes false ones likelier
};

struct AprilTagLandmark {
  int id = 0;
  int hamming = 0;
  float decision_margin = 0.0f;
  // The corners in the image, in apriltag's order: for a tag seen upright from the front,
  // bottom-left, bottom-right, top-right, top-left (counter-clockwise in the image).
  std::array<hal::Pixel, 4> corners{};
  hal::Pixel center{};
  // The tag's pose in the camera frame (x right, y down, z forward): its centre, and its
  // axes as the columns of `rotation` (row-major R, camera = R * tag + t). The tag's axes:
  // x to the right along it as printed, y up it, z out of its printed face (towards a
  // camera that reads it).
  hal::Vec3 translation_m{};
  std::array<std::array<double, 3>, 3> rotation{};
  double reprojection_px = 0.0;  // RMS of the corners against the fitted pose
  hal::Timestamp capture_time;
};

class AprilTagReader {
 public:
  // Throws std::invalid_argument for a bad tag size or intrinsics without a size.
  AprilTagReader(AprilTagConfig config, hal::CameraIntrinsics intrinsics);
  ~AprilTagReader();
  AprilTagReader(const AprilTagReader&) = delete;
  AprilTagReader& operator=(const AprilTagReader&) = delete;

  // The tags in a YUYV or GREY frame of the intrinsics' size, into `out`; returns how many
  // (at most out.size()). Any other frame reads nothing and counts as unreadable.
  std::size_t read(const hal::FrameView& frame, std::span<AprilTagLandmark> out);
  std::uint64_t unreadable_frames() const { return unreadable_frames_; }

 private:
  struct Detector;
  AprilTagConfig config_;
  hal::CameraIntrinsics k_;
  std::vector<std::uint8_t> luma_;
  std::unique_ptr<Detector> detector_;
  std::uint64_t unreadable_frames_ = 0;
};

}  // namespace touchline::vision
