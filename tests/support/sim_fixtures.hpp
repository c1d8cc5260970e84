#pragma once
// The simulated world most device tests start from: a walled rectangle centred on the
// origin, a small differential-drive robot at the origin facing +x, and nothing random:
// no slip, no radius error, wheels that reach their speed at once. A test adds what it
// is about (noise, a ball, walls) to the copy it gets.

#include <gtest/gtest.h>

#include "touchline/mocks/sim_world.hpp"

namespace touchline::testing {

inline mocks::SimWorldConfig quiet_world(double length_m = 4.0, double width_m = 3.0, bool walled = true) {
  mocks::SimWorldConfig c;
  c.field = {length_m, width_m, walled, {}};
  c.robot.wheel_radius_m = 0.025;
  c.robot.wheel_base_m = 0.15;
  c.robot.motor_time_constant_s = 0.0;
  c.robot.slip_std = 0.0;
  c.robot.radius_error_std = 0.0;
  return c;
}

// Configures and starts a device, failing the test if either step fails.
template <class D>
void bring_up(D& d) {
  ASSERT_TRUE(d.configure().ok());
  ASSERT_TRUE(d.start().ok());
}

}  // namespace touchline::testing
