#pragma once
// The paper methods a board can run beside its fusing filter ([localization] compare), each
// built from the board's keys. One branch per method in paper_methods.cpp.

#include <memory>
#include <string>
#include <vector>

#include "touchline/boards/board.hpp"
#include "touchline/localization/paper_method.hpp"

namespace touchline::boards {

// The names [localization] compare and fuse accept for a paper method (not "ballblaster",
// whose EKF the localizer runs itself).
const std::vector<std::string>& paper_method_names();

// Throws BoardError naming the board file and the key for a method the board cannot run
// (a missing device or task, a calibration file that does not load).
std::unique_ptr<localization::PaperMethod> make_paper_method(const Board& board, const std::string& name);

// A paper method's refusal: a BoardError at the [localization] key `key` of the board file.
[[noreturn]] void refuse_method(const Board& board, const std::string& key, const std::string& what,
                                const std::string& hint = {});

}  // namespace touchline::boards
