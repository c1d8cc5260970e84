#pragma once
// Reading QR-code landmarks (SanBot paper sec. 4.1) with zxing-cpp: the codes in a frame, or
// in the part of it where the omnidirectional camera saw a candidate (sec. 4.4: the front
// camera is turned to the bearing the omnidirectional one gives). Each decoded text is parsed
// as a landmark payload (landmark_payload.hpp); a payload that fails is dropped and counted
// by its reason. The luma plane is read where it lies: a YUYV frame's Y bytes with a pixel
// stride of 2, a GREY frame as it is.
// zxing-cpp allocates while it decodes: this runs on the camera's own thread, not in a tick.

#include <array>
#include <cstdint>
#include <optional>
#include <span>

#include "touchline/hal/camera.hpp"
#include "touchline/hal/camera_model.hpp"
#include "touchline/vision/landmark_payload.hpp"

namespace touchline::vision {

// A rectangle of the image, in pixels; clipped to the frame when read.
struct ImageRegion {
  int left = 0;
  int top = 0;
  int width = 0;
  int height = 0;
};

struct QrLandmark {
  LandmarkPayload payload;
  // The code's module square in the image, as printed: top-left, top-right, bottom-right,
  // bottom-left (the three finder patterns sit at the first, second and fourth); refined to
  // sub-pixel when the finder rings allow (stats().refined counts them).
  std::array<hal::Pixel, 4> corners{};
  bool refined = false;  // corners to sub-pixel (qr_corner_refinement.hpp), not the decoder's whole pixels
  hal::Pixel center() const;
  hal::Timestamp capture_time;
};

struct QrReadStats {
  std::uint64_t frames = 0;
  std::uint64_t decoded = 0;   // QR symbols zxing-cpp decoded
  std::uint64_t accepted = 0;  // of them, payloads that passed
  std::uint64_t refined = 0;   // of them, with corners refined to sub-pixel (the decoder's kept otherwise)
  std::array<std::uint64_t, kPayloadErrorCount> rejected{};  // by PayloadError
};

// The front camera's reading of one frame, as the robot's front_camera task publishes it:
// the codes read in the column an omnidirectional candidate's bearing gave.
struct FrontCodePercepts {
  static constexpr std::size_t kMaxCodes = 4;
  hal::Timestamp capture_time{};
  double guide_bearing_rad = 0.0;  // the candidate's bearing the column was cut around
  std::size_t count = 0;
  std::array<QrLandmark, kMaxCodes> codes{};
};

class QrLandmarkReader {
 public:
  explicit QrLandmarkReader(PayloadLimits limits);

  // Reads the landmarks in `region` (the whole frame when nullopt) of a YUYV or GREY frame,
  // into `out`; returns how many (at most out.size()). Other pixel formats read nothing and
  // count as an unreadable frame.
  std::size_t read(const hal::FrameView& frame, std::span<QrLandmark> out,
                   std::optional<ImageRegion> region = std::nullopt);
  // The same on a bare luma plane (`pixel_stride` 1 for grey, 2 for YUYV's Y bytes).
  std::size_t read_luma(const std::uint8_t* luma, int width, int height, int row_stride, int pixel_stride,
                        std::span<QrLandmark> out, std::optional<ImageRegion> region = std::nullopt);

  const QrReadStats& stats() const { return stats_; }
  std::uint64_t unreadable_frames() const { return unreadable_frames_; }
  // The last rejected payload's reason (static text), or nullptr.
  const char* last_rejection() const { return last_rejection_; }

 private:
  PayloadLimits limits_;
  QrReadStats stats_;
  std::uint64_t unreadable_frames_ = 0;
  const char* last_rejection_ = nullptr;
};

// The column of a perspective image where a landmark at `bearing_rad` (left of the optical
// axis positive, as the head's pan) appears, `half_width_rad` either side, the full height:
// where to read when another sensor gave the bearing. nullopt when it is outside the image.
std::optional<ImageRegion> region_for_bearing(const hal::CameraIntrinsics& k, double bearing_rad,
                                              double half_width_rad);

}  // namespace touchline::vision
