#pragma once
// The board keys of a software wheel-speed loop (control::WheelController), shared by the
// `pid` drive backend and the `sim` one with loop = "pid", and the names of the wheels.

#include <string>
#include <vector>

#include "touchline/boards/schema.hpp"
#include "touchline/control/wheel_controller.hpp"
#include "touchline/hal/wheel_drive.hpp"

namespace touchline::boards {

std::vector<ParamSpec> wheel_loop_params();
control::WheelControllerConfig wheel_loop_config(const ParamSet& backend_params, const hal::WheelGeometry& geometry);

// "left" and "right" for a differential drive; "wheel0", "wheel1", ... for an omni base.
std::string wheel_name(const hal::WheelGeometry& geometry, std::size_t wheel);

}  // namespace touchline::boards
