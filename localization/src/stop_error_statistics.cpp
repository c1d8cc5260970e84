#include "touchline/localization/stop_error_statistics.hpp"

#include <algorithm>
#include <cmath>

namespace touchline::localization {

void StopErrorStatistics::add(std::uint64_t visit, const hal::Pose2& estimate, const hal::Pose2& truth) {
  if (current_.n > 0 && visit != visit_) {
    fold(current_, closed_);
    current_ = {};
  }
  visit_ = visit;
  const double dx = estimate.x_m - truth.x_m;
  const double dy = estimate.y_m - truth.y_m;
  current_.dx += std::abs(dx);
  current_.dy += std::abs(dy);
  current_.dheading += std::abs(hal::wrap_angle(estimate.theta_rad - truth.theta_rad));
  current_.position += std::hypot(dx, dy);
  ++current_.n;
}

void StopErrorStatistics::fold(const Sums& visit, Totals& into) {
  if (visit.n == 0) return;
  const auto n = static_cast<double>(visit.n);
  into.of_means.dx += visit.dx / n;
  into.of_means.dy += visit.dy / n;
  into.of_means.dheading += visit.dheading / n;
  into.of_means.position += visit.position / n;
  ++into.of_means.n;
  into.worst_position = std::max(into.worst_position, visit.position / n);
  into.worst_heading = std::max(into.worst_heading, visit.dheading / n);
}

StopErrorStatistics::Totals StopErrorStatistics::with_open_visit() const {
  Totals t = closed_;
  fold(current_, t);
  return t;
}

std::uint64_t StopErrorStatistics::stops() const { return with_open_visit().of_means.n; }

namespace {
double mean(double sum, std::uint64_t n) { return n == 0 ? 0.0 : sum / static_cast<double>(n); }
}  // namespace

double StopErrorStatistics::mean_abs_dx_m() const {
  const auto t = with_open_visit();
  return mean(t.of_means.dx, t.of_means.n);
}
double StopErrorStatistics::mean_abs_dy_m() const {
  const auto t = with_open_visit();
  return mean(t.of_means.dy, t.of_means.n);
}
double StopErrorStatistics::mean_abs_dheading_rad() const {
  const auto t = with_open_visit();
  return mean(t.of_means.dheading, t.of_means.n);
}
double StopErrorStatistics::mean_position_error_m() const {
  const auto t = with_open_visit();
  return mean(t.of_means.position, t.of_means.n);
}
double StopErrorStatistics::worst_position_error_m() const { return with_open_visit().worst_position; }
double StopErrorStatistics::worst_abs_dheading_rad() const { return with_open_visit().worst_heading; }

}  // namespace touchline::localization
