#pragma once
// How far an estimate is from the truth while the robot stands at the stops of a route,
// the stop-and-locate papers' measures: the mean absolute errors in x, y and heading of
// the SanBot paper (seeds 003, sec. 5, Table 2: "the average error ... 3 cm in x, 5 cm in
// y, and the orientation error was 4 degrees") and the mean position error of the SAURO
// paper (seeds 002, sec. 4, Table 1: estimated against real location at each stop).
//
// Samples come in visits, one per stop made, numbered by the caller; each visit's
// samples are averaged first and then the visits' averages, so that every stop weighs
// the same, as every row of the papers' tables does. Allocates nothing.

#include <cstdint>

#include "touchline/hal/geometry.hpp"

namespace touchline::localization {

class StopErrorStatistics {
 public:
  // A sample of `estimate` against `truth` at the stop `visit`; a new visit number closes
  // the visit before it.
  void add(std::uint64_t visit, const hal::Pose2& estimate, const hal::Pose2& truth);

  std::uint64_t stops() const;  // visits with a sample
  // Means over the stops of each stop's mean; 0 with no stop.
  double mean_abs_dx_m() const;
  double mean_abs_dy_m() const;
  double mean_abs_dheading_rad() const;
  double mean_position_error_m() const;
  // The worst stop's mean position error, and its mean heading error.
  double worst_position_error_m() const;
  double worst_abs_dheading_rad() const;

 private:
  struct Sums {
    double dx = 0.0, dy = 0.0, dheading = 0.0, position = 0.0;
    std::uint64_t n = 0;
  };
  struct Totals {
    Sums of_means;  // n: visits
    double worst_position = 0.0;
    double worst_heading = 0.0;
  };
  static void fold(const Sums& visit, Totals& into);
  Totals with_open_visit() const;

  std::uint64_t visit_ = 0;
  Sums current_;
  Totals closed_;
};

}  // namespace touchline::localization
