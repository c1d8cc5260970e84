#pragma once
// A scenario board's text, changed by a test, run in virtual time: written into a
// TempBoardDir beside copies of the repository's fields/ and paths/, as boards/ has them.

#include <cctype>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "temp_board.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/robot.hpp"

namespace touchline::testing {

// The text of boards/NAME.
inline std::string sample_board_text(const std::string& name) {
  std::ifstream in(source_dir() / "boards" / name);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The run of `text` for `duration_s` with `seed`, its track kept.
inline boards::RunSummary run_board_text(const std::string& text, double duration_s, std::uint64_t seed) {
  TempBoardDir dir;
  std::filesystem::copy(source_dir() / "boards" / "paths", dir.path() / "paths");  // route files
  boards::RunOptions o;
  o.duration_s = duration_s;
  o.seed = seed;
  o.keep_track = true;
  return boards::run_robot(boards::load_board(dir.write("board.toml", text)), o);
}

// A test parameter's words as a GoogleTest name: each other character an underscore.
inline std::string test_name(std::string words) {
  for (auto& c : words) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return words;
}

}  // namespace touchline::testing
