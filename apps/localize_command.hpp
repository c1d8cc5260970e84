#pragma once
// `touchline localize train-bpn`: the AVBSLS improved IBDMS (paper 000, sec. 3.6, 4.6): from
// the IBDMS calibration samples (the CSV of `touchline calibrate ibdms`), fits IBDMS on each
// axis and trains one BPN per mode (near on F_H, mid on F_V: 2 inputs, 10 hidden, learning
// rate 0.1) to correct its distances; writes the weights file localization::Avbsls reads.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

namespace touchline::apps {

struct LocalizeArgs {
  std::string samples;
  std::string frame = "320x240";
  double width_cm = 20.0;
  double height_cm = 60.0;
  int epochs = 20000;
  double rate = 0.1;
  std::uint64_t seed = 1;
  std::string out = "avbsls-bpn.toml";
};

struct LocalizeCommands {
  CLI::App* train_bpn = nullptr;
};

void add_localize_commands(CLI::App& app, LocalizeArgs& args, LocalizeCommands& commands);
bool localize_command_chosen(const LocalizeCommands& commands);
// Exit status: 0 done, 1 unreadable or unusable samples, or the file not written, 2 usage.
int run_localize_command(const LocalizeArgs& args, const LocalizeCommands& commands);

}  // namespace touchline::apps
