#pragma once
// Route files: the waypoints of a route for the path follower, one a line, in the field
// frame, as CSV:
//
//   x, y[, heading_deg[, stop_s]]      metres, degrees counter-clockwise from +x, seconds
//
// '#' starts a comment; blank lines are skipped; the first line may be a header naming
// the columns (x, y, heading_deg, stop_s, or the first of them). A row with a stop time
// above 0 or a heading is a stop (control/route.hpp); an empty heading cell means none.
// Each waypoint must lie in the field's area, a stop time must be 0 or more, and a route
// needs two waypoints. Every fault is a Diagnostic (file, line, column, what was expected
// and what was found), as in board files; a file's every fault is reported at once.

#include <filesystem>

#include "touchline/boards/board.hpp"
#include "touchline/boards/diagnostics.hpp"
#include "touchline/control/route.hpp"

namespace touchline::boards {

// The route in `file`, checked against `field`; faults go to `diags`. Its loop flag is
// left as Route's default: the board decides ([motion] loop).
control::Route read_route_file(const std::filesystem::path& file, const FieldSpec& field, Diagnostics& diags);

// The same; throws BoardError with every fault.
control::Route load_route_file(const std::filesystem::path& file, const FieldSpec& field);

}  // namespace touchline::boards
