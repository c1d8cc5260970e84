#pragma once
// The simulated world a board describes ([world], the field, the drive's geometry, the
// head's speed), for the robot and for tools that run one device against the world
// (`touchline pid step`).

#include <cstdint>

#include "touchline/boards/board.hpp"
#include "touchline/mocks/sim_world.hpp"

namespace touchline::boards {

// Whether any device of the board reads the simulated world.
bool board_simulates_any(const Board& board);

mocks::SimWorldConfig world_config(const Board& board, std::uint64_t seed, hal::Timestamp start);

}  // namespace touchline::boards
