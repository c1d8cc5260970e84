#pragma once
// How good an estimator is against the ground truth (issue #9, item 5): position and
// heading errors (RMSE, maximum, share within 10 cm and 30 cm), and the consistency of
// its covariance, the normalised estimation error squared (NEES) over (x, y, theta), with
// the share of samples inside its 95% bound (chi-square, 3 degrees of freedom: 7.81). A
// consistent estimator has a mean NEES near 3 and about 95% of its samples inside.
//
// A sample whose covariance is singular (dead reckoning from an exactly known start)
// counts for the errors but not for the NEES. On a field with a grid, it also counts the
// AVBSLS paper's measure: the share of estimates in the truth's 30 cm block
// (field::grid_block; either point off the grid counts as wrong). Allocates nothing.

#include <cstdint>

#include <optional>

#include "touchline/field/field.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/localization/pose_estimate.hpp"

namespace touchline::localization {

class ErrorStatistics {
 public:
  ErrorStatistics() = default;
  // With the field's grid, when it has one (kept by value: no reference to the field).
  explicit ErrorStatistics(const field::Field& field);

  void add(const PoseEstimate& estimate, const hal::Pose2& truth);

  std::uint64_t samples() const { return samples_; }
  double position_rmse_m() const;
  double position_error_max_m() const { return position_max_; }
  double heading_rmse_rad() const;
  double within_10cm() const;  // share of samples, 0 with none
  double within_30cm() const;
  std::uint64_t nees_samples() const { return nees_samples_; }
  double nees_mean() const;       // 0 with no NEES sample
  double nees_within_95() const;  // share of the NEES samples inside the bound
  // The share of samples in the truth's grid block; nullopt without a grid.
  std::optional<double> correct_block_rate() const;
  // The share of samples within half a block of the truth in x and in y: the rate the
  // paper's protocol gives (the robot stood at its block's centre, sec. 5.2), for a robot
  // anywhere; nullopt without a grid.
  std::optional<double> centred_block_rate() const;

  static constexpr double kNees95 = 7.814727903251178;  // chi2_quantile(0.95, 3)

 private:
  std::uint64_t samples_ = 0;
  double position_sq_sum_ = 0.0;
  double heading_sq_sum_ = 0.0;
  double position_max_ = 0.0;
  std::uint64_t within_10cm_ = 0;
  std::uint64_t within_30cm_ = 0;
  std::uint64_t nees_samples_ = 0;
  double nees_sum_ = 0.0;
  std::uint64_t nees_inside_ = 0;
  field::Field grid_;  // only its size and grid are used
  bool has_grid_ = false;
  std::uint64_t in_block_ = 0;
  std::uint64_t in_centred_block_ = 0;
};

}  // namespace touchline::localization
