#pragma once
// The [localization] section of a board file: the method the localization task runs
// (dead reckoning alone, or the fusing filter of every measurement the board has), the
// odometry's error model, and the noise the filter assumes for each kind of measurement.

#include <vector>

#include "touchline/boards/board.hpp"
#include "touchline/boards/diagnostics.hpp"
#include "touchline/boards/schema.hpp"
#include "touchline/localization/robot_localizer.hpp"

namespace touchline::boards {

const std::vector<ParamSpec>& localization_keys();

// The checks that need the whole board: what a compared method needs.
void check_localization(const Board& board, Diagnostics& diagnostics);

// The fused method's configuration, starting at `start` (the board's [world] start on a
// simulated robot). Throws BoardError when a compared method cannot be set up.
localization::RobotLocalizerConfig robot_localizer_config(const Board& board, const hal::Pose2& start);

}  // namespace touchline::boards
