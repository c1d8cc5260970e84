#pragma once
// One odometry step as the fusing filter consumes it and WheelOdometry produces it.

#include <array>

#include "touchline/hal/time.hpp"

namespace touchline::localization {

// The body's displacement over one odometry step, in the robot's frame at the step's
// start, applied along the mid-step heading theta + dtheta/2 (the Ball Blaster model,
// paper 004 section 5.1), with the row-major covariance of (dx, dy, dtheta). `stamp` is
// the step's end.
struct OdometryIncrement {
  hal::Timestamp stamp;
  double dx_m = 0.0;
  double dy_m = 0.0;
  double dtheta_rad = 0.0;
  std::array<double, 9> covariance{};
};

}  // namespace touchline::localization
