#pragma once
// The ERSOW paper's method (001) as the robot runs it ([localization] compare = ["ersow"]):
// each new omni frame's L corners (vision::OmniPercepts) named by the field's L corners they
// are predicted at, and the pose from two of them (ersow_fix, eqs. 1-15).
//
// Which corner is which: the paper's SSD network names its two landmarks by their look (it
// is trained on each); a line corner alone does not say which of the field's it is. Here each
// seen corner is put on the floor through the method's own distance model (eqs. 1-3) and
// compared with where the fused filter's estimate predicts each of the field's L corners
// ([[corners]] kind "L"): a seen corner is that field corner when it is the only one within
// gate_m, and the only seen corner within gate_m of it. A seen corner near two field corners,
// or one of two seen corners near the same field corner, is ambiguous and not used. Of the
// named corners, every pair is tried and the fix with the smallest position covariance kept.
// Allocates nothing per call.

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "touchline/field/field.hpp"
#include "touchline/localization/ersow.hpp"
#include "touchline/localization/paper_method.hpp"

namespace touchline::localization {

struct ErsowMethodConfig {
  double pixel_std_px = 1.0;  // a corner's pixel error, each of u and v (the fix's covariance)
  double gate_m = 0.5;        // how far from its predicted place a seen corner may be
  ErsowConfig fix{};
};

// What the method did with the frames it was given.
struct ErsowCounters {
  std::uint64_t frames = 0;           // new omni frames (each an attempt)
  std::uint64_t corners_seen = 0;     // L corners the frames had
  std::uint64_t corners_matched = 0;  // named as one of the field's L corners
  std::uint64_t corners_ambiguous = 0;  // within the gate of two, or sharing one
  std::uint64_t corners_unmatched = 0;  // within the gate of none (another junction, a false L), or no distance
  std::uint64_t frames_with_pair = 0;   // frames with two or more named corners
};

class ErsowMethod final : public PaperMethod {
 public:
  // `range` is the distance model (eq. 3 or a better fit). Throws std::invalid_argument when
  // the field has fewer than two L corners, or for a gate or pixel error that is not positive.
  ErsowMethod(const field::Field& field, std::shared_ptr<const RadialRange> range, ErsowMethodConfig config = {});

  PoseFix locate(const MethodInputs& in) override;

  const ErsowCounters& counters() const { return counters_; }

 private:
  struct FieldCorner {
    std::uint16_t index = 0;  // into the field's corners
    Eigen::Vector2d position = Eigen::Vector2d::Zero();
  };
  std::shared_ptr<const RadialRange> range_;
  ErsowMethodConfig config_;
  std::vector<FieldCorner> corners_;  // the field's L corners
  std::vector<int> claimed_;          // per field corner: how many seen corners are within its gate
  ErsowCounters counters_;
};

}  // namespace touchline::localization
