#include "touchline/localization/error_statistics.hpp"

#include <algorithm>
#include <cmath>

#include "touchline/localization/pose_fix.hpp"

namespace touchline::localization {

namespace {
double share(std::uint64_t part, std::uint64_t whole) {
  return whole == 0 ? 0.0 : static_cast<double>(part) / static_cast<double>(whole);
}
}  // namespace

ErrorStatistics::ErrorStatistics(const field::Field& field) : has_grid_(field.grid.has_value()) {
  grid_.grid = field.grid;
}

void ErrorStatistics::add(const PoseEstimate& e, const hal::Pose2& truth) {
  if (has_grid_) {
    const auto at = field::grid_block(grid_, e.pose.x_m, e.pose.y_m);
    const auto should = field::grid_block(grid_, truth.x_m, truth.y_m);
    in_block_ += at && should && *at == *should ? 1 : 0;
    const double half = grid_.grid->block_m / 2.0;
    in_centred_block_ += std::abs(e.pose.x_m - truth.x_m) < half && std::abs(e.pose.y_m - truth.y_m) < half ? 1 : 0;
  }
  const double dp = std::hypot(e.pose.x_m - truth.x_m, e.pose.y_m - truth.y_m);
  const double dh = hal::wrap_angle(e.pose.theta_rad - truth.theta_rad);
  ++samples_;
  position_sq_sum_ += dp * dp;
  heading_sq_sum_ += dh * dh;
  position_max_ = std::max(position_max_, dp);
  within_10cm_ += dp <= 0.10 ? 1 : 0;
  within_30cm_ += dp <= 0.30 ? 1 : 0;
  const double nees = pose_nees(e, truth);
  if (std::isfinite(nees)) {
    ++nees_samples_;
    nees_sum_ += nees;
    nees_inside_ += nees <= kNees95 ? 1 : 0;
  }
}

double ErrorStatistics::position_rmse_m() const {
  return samples_ == 0 ? 0.0 : std::sqrt(position_sq_sum_ / static_cast<double>(samples_));
}
double ErrorStatistics::heading_rmse_rad() const {
  return samples_ == 0 ? 0.0 : std::sqrt(heading_sq_sum_ / static_cast<double>(samples_));
}
double ErrorStatistics::within_10cm() const { return share(within_10cm_, samples_); }
double ErrorStatistics::within_30cm() const { return share(within_30cm_, samples_); }
double ErrorStatistics::nees_mean() const {
  return nees_samples_ == 0 ? 0.0 : nees_sum_ / static_cast<double>(nees_samples_);
}
double ErrorStatistics::nees_within_95() const { return share(nees_inside_, nees_samples_); }
std::optional<double> ErrorStatistics::correct_block_rate() const {
  if (!has_grid_) return std::nullopt;
  return share(in_block_, samples_);
}
std::optional<double> ErrorStatistics::centred_block_rate() const {
  if (!has_grid_) return std::nullopt;
  return share(in_centred_block_, samples_);
}

}  // namespace touchline::localization
