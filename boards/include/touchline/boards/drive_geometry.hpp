#pragma once
// The wheel geometry a board's [devices.drive] describes, for every backend of the drive
// and for the odometry and motion tasks that must agree with it.

#include "touchline/boards/board.hpp"
#include "touchline/boards/schema.hpp"
#include "touchline/hal/wheel_drive.hpp"

namespace touchline::boards {

// From the drive role's parameters (base, wheel_count, wheel_radius_m, wheel_base_m,
// base_radius_m, wheel_angles_deg, counts_per_rev, max_wheel_speed_rad_s), already
// validated by the role's schema. Omni wheels without wheel_angles_deg are spread evenly,
// the first straight ahead.
hal::WheelGeometry drive_geometry(const ParamSet& role_params);

// Whether the drive's wheel-speed loops run in software, so that the board needs a
// `wheels` task: the `pid` backend, and the `sim` backend with loop = "pid".
bool runs_wheel_loops(const DeviceSpec& drive);

}  // namespace touchline::boards
