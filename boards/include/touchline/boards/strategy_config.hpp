#pragma once
// The [strategy] section of a board file: the Ball Blaster state machine that the
// strategy task runs instead of the motion task's path (docs/strategy.md).

#include <vector>

#include "touchline/behaviour/ball_blaster_strategy.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/diagnostics.hpp"
#include "touchline/boards/schema.hpp"

namespace touchline::boards {

const std::vector<ParamSpec>& strategy_keys();

// The checks that need the whole board: a goal to attack in the field, and one task
// that drives (motion or strategy, not both).
void check_strategy(const Board& board, Diagnostics& diagnostics);

// The field's goal that [strategy] attack_goal names, as an index into its goals.
std::size_t attack_goal_index(const Board& board);

behaviour::BallBlasterConfig ball_blaster_config(const Board& board);

}  // namespace touchline::boards
