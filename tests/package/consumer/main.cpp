// board-hash BOARD SECONDS: plays a board's match through the installed library and
// prints its trace hash and ticks, which must be the installed touchline's for the same board.

#include <cstdio>
#include <cstdlib>
#include <exception>

#include "touchline/boards/board.hpp"
#include "touchline/boards/robot.hpp"
#include "touchline/version.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: board-hash BOARD SECONDS\n");
    return 2;
  }
  try {
    const auto board = touchline::boards::load_board(argv[1]);
    touchline::boards::RunOptions options;
    options.duration_s = std::atof(argv[2]);
    const auto summary = touchline::boards::run_robot(board, options);
    std::printf("touchline %s ticks %llu trace_hash %s\n", touchline::kVersion,
                static_cast<unsigned long long>(summary.ticks), summary.trace_hash.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "board-hash: %s\n", e.what());
    return 1;
  }
  return 0;
}
