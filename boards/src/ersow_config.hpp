#pragma once
// The ERSOW method's board keys ([localization] ersow_*) and its construction from them.

#include <array>
#include <memory>
#include <optional>
#include <vector>

#include "touchline/boards/board.hpp"
#include "touchline/boards/diagnostics.hpp"
#include "touchline/localization/ersow_method.hpp"

namespace touchline::boards {

const std::vector<ParamSpec>& ersow_localization_keys();
// compare = ["ersow"] needs the omni_camera task (its L corners) and a distance model.
void check_ersow(const Board& board, Diagnostics& d);
// Throws BoardError naming the board file and key (a calibration file that does not load,
// a form it does not have).
std::unique_ptr<localization::ErsowMethod> make_ersow_method(const Board& board);
// The paper's static fixes (Table III) are scored where the truth is in this rectangle of the
// field, [x_min, x_max, y_min, y_max]; nullopt: at every stop.
std::optional<std::array<double, 4>> ersow_static_area(const Board& board);

}  // namespace touchline::boards
