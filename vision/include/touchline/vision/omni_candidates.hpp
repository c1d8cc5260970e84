#pragma once
// Landmark candidates in an omnidirectional camera's ring image (SanBot paper sec. 4.3): the
// ring between the inner radius R1 and the outer radius R2 is unrolled into a panorama of
// H = R2 - R1 rows and W = 2 pi H / 2 columns (eq. 5) through maps computed once, with
// W_d columns of each end repeated at the other (so a landmark across the seam is whole),
// in one cv::remap; then erosion, Canny, the rectangles the edges close, the removal of
// rectangles nested in others, and each candidate's bearing from its column (eq. 6).
// Row 0 is the outer radius (for the SanBot cone mirror, the horizon) so that walls stand
// upright. Bearings are in the robot's frame, left of the heading positive (the image's up
// is the heading; seen in one mirror, the image's right is the robot's left).
// All buffers are allocated at construction; OpenCV's findContours allocates per frame.

#include <array>
#include <cstdint>
#include <memory>
#include <span>

#include "touchline/hal/camera.hpp"
#include "touchline/hal/camera_model.hpp"

namespace touchline::vision {

struct OmniCandidateConfig {
  int duplicated_columns = 40;  // W_d
  int erosion_px = 3;           // the square structuring element's side
  double canny_low = 40.0;
  double canny_high = 120.0;
  int min_width_px = 4;         // in the panorama
  int min_height_px = 8;
  int max_width_px = 40;        // a 0.165 m code nearer than 0.5 m is wider (2.1 px per degree)
  double min_fill = 0.5;        // the contour's area over its bounding rectangle's
};

struct OmniCandidate {
  // In the panorama, extended columns (0 .. W + 2 W_d).
  int left = 0, top = 0, width = 0, height = 0;
  double bearing_rad = 0.0;  // (-pi, pi], left of the heading positive
};

// One omni frame's candidates, as the robot's omni_candidates task publishes them.
struct OmniCandidatePercepts {
  static constexpr std::size_t kMaxCandidates = 8;
  hal::Timestamp capture_time{};
  bool processed = false;  // false: the frame could not be read (its size or format)
  std::size_t count = 0;
  std::array<OmniCandidate, kMaxCandidates> candidates{};
};

// The candidate the SanBot robot turns toward (sec. 4.4, "the robot turns towards the nearest
// landmark"): the nearest in bearing, the least turn (the paper's aim is to spare motion; a
// candidate's height in the panorama says little of its distance, as a cupboard's side or a
// door frame is a candidate too). nullptr when there is none.
const OmniCandidate* nearest_candidate(const OmniCandidatePercepts& p);

class OmniCandidateFinder {
 public:
  // Throws std::invalid_argument when the ring is empty or outside the image.
  OmniCandidateFinder(const hal::OmniIntrinsics& k, OmniCandidateConfig config);
  ~OmniCandidateFinder();
  OmniCandidateFinder(const OmniCandidateFinder&) = delete;
  OmniCandidateFinder& operator=(const OmniCandidateFinder&) = delete;

  int panorama_width() const { return width_; }   // W
  int panorama_height() const { return height_; }  // H
  int duplicated_columns() const { return config_.duplicated_columns; }

  // The candidates in a YUYV or GREY frame of the intrinsics' size, into `out`, returns
  // how many (at most out.size()); a frame of another size or format gives none and is counted.
  std::size_t find(const hal::FrameView& frame, std::span<OmniCandidate> out);
  std::uint64_t unreadable_frames() const { return unreadable_frames_; }

  // Eq. (6): the bearing of an extended panorama column.
  double bearing_of_column(double column) const;
  // The last frame's extended panorama (H rows of W + 2 W_d bytes), for tests and tools.
  const std::uint8_t* panorama() const;

 private:
  struct Buffers;
  hal::OmniIntrinsics k_;
  OmniCandidateConfig config_;
  int width_ = 0, height_ = 0;
  std::unique_ptr<Buffers> buffers_;
  std::uint64_t unreadable_frames_ = 0;
};

}  // namespace touchline::vision
