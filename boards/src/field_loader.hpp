#pragma once
// Loading a field file (private to boards/): [field] and its arrays of lines, circles,
// goals, poles, beacons, coded landmarks, corners and walls, and the optional [grid].

#include <filesystem>
#include <string>

#include "touchline/boards/diagnostics.hpp"
#include "touchline/field/field.hpp"

namespace touchline::boards {

// Fills `out` from `path`; every problem goes to `diagnostics` (file, line, column, hint).
void load_field_file(const std::filesystem::path& path, Diagnostics& diagnostics, field::Field& out);

}  // namespace touchline::boards
