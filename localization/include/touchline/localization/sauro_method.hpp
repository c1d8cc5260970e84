#pragma once
// The SAURO self-location (paper 002) as the robot runs it: each new frame's bright spots
// (the frame pipeline's beacon stage) and the newest compass heading give one fix, by the
// paper's three-landmark ellipse (sec. 3) or, to compare, the least-squares pose
// (sauro.hpp). A paper method (paper_method.hpp): the board's [localization] compare =
// ["sauro"] runs it beside the fusing filter.
//
// Which spot is which beacon. The paper's LEDs all look alike and the paper does not say
// how it tells them apart (its path positions are known beforehand, sec. 4). Here each
// spot is matched by its direction in the field: the compass heading plus the spot's
// bearing, against each beacon's direction predicted from the fused filter's estimate
// (MethodInputs::estimate: the robot's own belief, never the truth). A beacon is a
// candidate when the two differ by at most gate_sigmas standard deviations of the
// prediction (the estimate's position covariance seen from that beacon's range, the
// compass's and the bearing's variances). A spot with no candidate is not used (a
// reflection, a lamp); a spot with two or more candidates is ambiguous and not used; two
// spots on one beacon are both dropped. So a poor estimate gives no fix rather than a
// wrong one.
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
  double compass_std_rad = 0.026;   // the heading's, when the compass gives no variance
  double gate_sigmas = 3.0;         // the match gate, in standard deviations of the prediction
  SauroSolver solver = SauroSolver::ellipse;
  SauroConfig geometry;
};

struct SauroMethodCounters {
  std::uint64_t frames = 0;          // frames with at least one spot, a compass and an estimate
  std::uint64_t spots_matched = 0;
  std::uint64_t spots_unmatched = 0;  // no beacon within the gate
  std::uint64_t spots_ambiguous = 0;  // more than one beacon within it, or a beacon claimed twice
};

class SauroMethod final : public PaperMethod {
 public:
  // Throws std::invalid_argument for fewer than two or more than kMaxBeacons beacons, or
  // standard deviations or a gate that are not positive.
  explicit SauroMethod(const SauroMethodConfig& config);

  PoseFix locate(const MethodInputs& in) override;

  const SauroMethodCounters& counters() const { return counters_; }
  // The last three-landmark solution (its pair fixes, box and ellipse), for tests and plots.
  const SauroTriangle& last_triangle() const { return triangle_; }

 private:
  SauroMethodConfig config_;
  std::array<Eigen::Vector2d, SauroMethodConfig::kMaxBeacons> beacons_{};
  std::size_t beacon_count_ = 0;
  SauroMethodCounters counters_;
  SauroTriangle triangle_;
};

}  // namespace touchline::localization
