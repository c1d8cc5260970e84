#pragma once
// `touchline pid step`: a step test of one wheel's speed loop on the board's drive (the
// simulated world in virtual time, or the robot's own motors on the real clock), printing
// rise time, overshoot, steady-state error and settling time, and writing a plot.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>
#include <vector>

namespace touchline::apps {

struct PidArgs {
  std::string board_file;
  std::string wheel = "left";
  double speed_m_s = 0.5;
  double duration_s = 1.0;
  double before_s = 0.1;
  std::string plot;  // default: pid-step-<wheel>.svg
  std::string csv;
  std::vector<std::string> sim;
  std::uint64_t seed = 1;
  bool yes = false;
};

struct PidCommands {
  CLI::App* step = nullptr;
};

void add_pid_commands(CLI::App& app, PidArgs& args, PidCommands& commands);
bool pid_command_chosen(const PidCommands& commands);
// Exit status: 0 done, 1 the drive failed during the test, 2 a usage or board error.
// Throws boards::BoardError for a board that does not load.
int run_pid_command(const PidArgs& args, const PidCommands& commands);

}  // namespace touchline::apps
