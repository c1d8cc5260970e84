// The stop-and-locate measures (localization/stop_error_statistics.hpp): each stop's
// samples averaged, then the stops', so that every stop weighs the same.

#include <gtest/gtest.h>

#include "touchline/localization/stop_error_statistics.hpp"

namespace hal = touchline::hal;
using touchline::localization::StopErrorStatistics;

TEST(StopErrorStatistics, AveragesEachStopThenTheStops) {
  StopErrorStatistics s;
  EXPECT_EQ(s.stops(), 0u);
  EXPECT_EQ(s.mean_position_error_m(), 0.0);
  const hal::Pose2 truth{1.0, 2.0, 0.5};
  // Stop 1: three samples, 3-4-5 off, then 0 off, then 3-4-5 off the other way.
  s.add(1, {1.3, 2.4, 0.6}, truth);
  s.add(1, {1.0, 2.0, 0.5}, truth);
  s.add(1, {0.7, 1.6, 0.4}, truth);
  // Stop 2: one sample, 1 m off in x.
  s.add(2, {2.0, 2.0, 0.5}, truth);
  EXPECT_EQ(s.stops(), 2u);
  // Stop 1's means: |dx| 0.2, |dy| 0.8/3, position 1/3, heading 0.2/3; stop 2's: 1, 0, 1, 0.
  EXPECT_NEAR(s.mean_abs_dx_m(), (0.2 + 1.0) / 2, 1e-12);
  EXPECT_NEAR(s.mean_abs_dy_m(), (0.8 / 3 + 0.0) / 2, 1e-12);
  EXPECT_NEAR(s.mean_position_error_m(), (1.0 / 3 + 1.0) / 2, 1e-12);
  EXPECT_NEAR(s.mean_abs_dheading_rad(), (0.2 / 3) / 2, 1e-12);
  EXPECT_NEAR(s.worst_position_error_m(), 1.0, 1e-12);
  EXPECT_NEAR(s.worst_abs_dheading_rad(), 0.2 / 3, 1e-12);
}

TEST(StopErrorStatistics, HeadingErrorsWrapAroundPi) {
  StopErrorStatistics s;
  s.add(7, {0.0, 0.0, 3.1}, {0.0, 0.0, -3.1});
  EXPECT_NEAR(s.mean_abs_dheading_rad(), 2 * M_PI - 6.2, 1e-12);
  EXPECT_EQ(s.stops(), 1u);
}
