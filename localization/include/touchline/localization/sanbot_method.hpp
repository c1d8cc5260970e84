#pragma once
// The SanBot paper's self-localization as the robot runs it (paper 003, sec. 4.4, Fig. 10):
// the omnidirectional camera finds landmark candidates; when one is within +-15 degrees of
// the heading, the front camera reads the QR code in the column of its bearing (the robot's
// front_camera task, vision/qr_landmark.hpp); and one code gives the whole pose, from the
// code's image (eqs. 1-4) and the pose its payload carries (eqs. 7-8, in the general form
// of sanbot.hpp).
//
// Each new front-camera reading is one attempt. Of its codes, the one nearest the camera
// (the tallest image) is measured: the paper takes one landmark per fix. The sighting's
// standard deviations are the paper's measured precision (sec. 4.2: 1.3 cm in distance,
// 2 degrees in the viewing angle); the bearing's is the corners' pixel noise over the
// focal length.
//
// The payload is parsed and range-checked by the reader (its format, its checksum, a pose
// on the field, a plausible size); here a code also must be the field's own coded landmark
// of that id: its centre within `max_code_offset_m`, its facing within
// `max_code_facing_error_rad` and its size within `max_code_size_error` of the map's (a
// code another robot holds up, or a misprint, is not a landmark of this field) unless the
// field lists none. A copy of a real landmark's code held up elsewhere passes all of
// these: its fix is then wrong by where it is held, and the filter's gate is what stops it
// (fusing_filter.hpp).

#include <array>
#include <cstddef>

#include "touchline/field/field.hpp"
#include "touchline/hal/camera_model.hpp"
#include "touchline/localization/paper_method.hpp"
#include "touchline/localization/sanbot.hpp"

namespace touchline::localization {

struct SanbotMethodConfig {
  hal::CameraIntrinsics front;       // the front camera's lens (distortion-free)
  // How the code's image is measured: each edge placed on its own (sighting_from_edges);
  // a code whose corners the reader could not refine to sub-pixel is then not measured
  // (feature_not_measured). Or the paper's eqs. (1)-(4) with eq. (2)'s width
  // (sighting_from_image), on any corners.
  enum class Measure { edges, width };
  Measure measure = Measure::edges;
  double range_std_m = 0.013;        // sec. 4.2
  double orientation_std_rad = 0.0349;  // 2 degrees, sec. 4.2
  double bearing_std_rad = 0.0017;   // 0.1 degree
  double max_code_offset_m = 0.1;
  double max_code_facing_error_rad = 0.1745;  // 10 degrees: the payload's th is whole degrees
  double max_code_size_error = 0.1;           // relative: a code printed at another scale
};

class SanbotMethod final : public PaperMethod {
 public:
  // The field's coded landmarks (by their numeric id, "L3" or "3") are what a payload is checked against.
  SanbotMethod(const field::Field& field, SanbotMethodConfig config);
  PoseFix locate(const MethodInputs& in) override;

  // Codes read whose payload did not match the field's landmark of its id (or named none):
  // another centre, facing or size.
  std::uint64_t foreign_codes() const { return foreign_codes_; }

 private:
  struct Known {
    int id = 0;
    field::Point2 center{};
    double facing_rad = 0.0;
    double size_m = 0.0;
  };
  bool on_the_map(const vision::LandmarkPayload& payload) const;
  SanbotMethodConfig config_;
  std::array<Known, 32> known_{};
  std::size_t known_count_ = 0;
  std::uint64_t foreign_codes_ = 0;
};

}  // namespace touchline::localization
