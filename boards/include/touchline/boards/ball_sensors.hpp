#pragma once
// What each channel of the ball_sensors role tells the robot (its `meanings` key): the
// Ball Blaster has two detectors across the roller ("ball held" when either sees the
// ball), one for a reverse collision and one for lift-off.

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "touchline/boards/board.hpp"

namespace touchline::boards {

inline constexpr std::array<std::string_view, 3> kBallSensorMeanings = {"ball_held", "reverse_collision", "lift_off"};

// One meaning per channel of a ball_sensors device: the role's `meanings`, or all
// "ball_held" when the board gives none (validated at load: one per channel, known names).
std::vector<std::string> ball_sensor_meanings(const DeviceSpec& spec);

}  // namespace touchline::boards
