#pragma once
// The SAURO self-location (paper 002) as the robot runs it: each new frame's bright spots
// (the frame pipeline's beacon stage) and the newest compass heading give one fix, by the
// paper's three-landmark ellipse (sec. 3) or, to compare, the least-squares pose
// (sauro.hpp). A paper method (paper_method.hpp): the board's [localization] compare =
// ["sauro"] runs it beside the fusing filter.
//
// Which spot is which beacon. The paper's LEDs all look alike and the paper does not say
// how it tells them apart (its path positions are known beforehand, sec. 4). Here the
// spots are matched by their directions in the field, the compass heading plus each spot's
// bearing, against the beacons' directions predicted from the fused filter's estimate
// (MethodInputs::estimate: the robot's own belief, never the truth). A heading error
// turns all the spots alike, so the match is of the pattern: each hypothesis "spot a is
// beacon b" fixes the common turn (it must be within gate_sigmas of the compass's standard
// deviation), and under it each spot goes to the one beacon whose prediction lies within
// gate_sigmas of that prediction's own uncertainty (the estimate's position covariance
// seen from the beacon's range, and the bearing's). The hypothesis that places the most
// spots wins. A spot with no beacon is not used (a reflection, a lamp); a spot with two
// beacons in its gate, or two spots on one beacon, are not used; and two different
// placements of as many spots are a tie, which is ambiguous (two LEDs seen, the heading
// not good enough to say which two): nothing is used. So a poor estimate gives no fix
// rather than a wrong one.
//
// With three beacons matched, the sec. 3 ellipse (or least squares over all of them);
// with two, the sec. 2 intersection of their sight lines; with fewer, no fix
// (too_few_landmarks). The paper locates the camera's centre of projection; the fix is
// moved back to the robot's centre by the camera's mount offset along the heading.
//
// locate() does not allocate: the beacons are copied at construction into fixed arrays.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "touchline/localization/paper_method.hpp"
#include "touchline/localization/sauro.hpp"

namespace touchline::localization {

enum class SauroSolver : std::uint8_t {
  ellipse,        // the paper's sec. 3: three pairwise fixes, the ellipse around them
  least_squares,  // beyond the paper: every matched bearing and the compass
};

struct SauroMethodConfig {
  static constexpr std::size_t kMaxBeacons = 8;
  std::span<const Eigen::Vector2d> beacons;  // on the floor plane, field frame; copied
  double camera_forward_m = 0.0;    // the head camera's pivot ahead of the robot's centre
  double bearing_std_rad = 0.001;   // a spot's bearing (the visual angle plus the pan)
  double compass_std_rad = 0.026;   // the heading's: its noise and its bias together
  double compass_offset_rad = 0.0;  // what the compass reads facing the field's +x axis
  double gate_sigmas = 3.0;         // the match gate, in standard deviations of the prediction
  SauroSolver solver = SauroSolver::ellipse;
  SauroConfig geometry;
};

struct SauroMethodCounters {
  std::uint64_t frames = 0;          // frames with at least one spot, a compass and an estimate
  std::uint64_t spots_matched = 0;
  std::uint64_t spots_unmatched = 0;  // not placed by the winning hypothesis
  std::uint64_t spots_ambiguous = 0;  // in a frame whose best placements tie
};

class SauroMethod final : public PaperMethod {
 public:
  // Throws std::invalid_argument for fewer than two or more than kMaxBeacons beacons, or
  // standard deviations or a gate that are not positive.
  explicit SauroMethod(const SauroMethodConfig& config);

  PoseFix locate(const MethodInputs& in) override;
  // An ellipse fix for the fusing filter: the paper's ellipse (sec. 3) is the spread of the
  // three pair fixes, which a heading error does not widen, since it turns all three
  // together; the paper says the orientation's uncertainty is the heading sensor's alone,
  // but the position's depends on it too. So the filter is given the ellipse plus the
  // heading's share, sigma_compass^2 v v^T with v the derivative of the fix (x, y, theta)
  // by the heading, correlations included. The fix scored as the method's keeps the
  // paper's ellipse. Other fixes (two landmarks, least squares) carry the compass already.
  PoseFix fusable(const PoseFix& fix) const;
  // [localization] fuse: the filter takes fusable(fix).
  void fuse(RobotLocalizer& localizer, const PoseFix& fix) override { localizer.add_fix(fusable(fix)); }

  const SauroMethodCounters& counters() const { return counters_; }
  // The last three-landmark solution (its pair fixes, box and ellipse), for tests and plots.
  const SauroTriangle& last_triangle() const { return triangle_; }

 private:
  SauroMethodConfig config_;
  std::array<Eigen::Vector2d, SauroMethodConfig::kMaxBeacons> beacons_{};
  std::size_t beacon_count_ = 0;
  SauroMethodCounters counters_;
  SauroTriangle triangle_;
  PoseFix fusion_;  // the last ellipse fix with the heading's share (fusable)
  bool has_fusion_ = false;
};

}  // namespace touchline::localization
