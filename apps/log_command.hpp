#pragma once
// `touchline replay FILE` and `touchline log info FILE`: the logs of `run --record`
// (docs/log-format.md).

#include <CLI/CLI.hpp>
#include <string>

namespace touchline::apps {

struct LogArgs {
  std::string file;
  std::string summary_file;
  bool quiet = false;
};

struct LogCommands {
  CLI::App* replay = nullptr;
  CLI::App* info = nullptr;
};

void add_log_commands(CLI::App& app, LogArgs& args, LogCommands& commands);
bool log_command_chosen(const LogCommands& commands);
// Exit status: 0 done (a replay: the recorded trace hash came out again, no divergence);
// 1 a replay that diverged or ended with another hash; 2 a file that is not a log this
// touchline reads.
int run_log_command(const LogArgs& args, const LogCommands& commands);

}  // namespace touchline::apps
