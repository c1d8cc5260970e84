#pragma once
// `touchline devices [--board FILE]`: the USB devices connected, with their ids, strings,
// sysfs paths and nodes; with a board, which of its device entries each one satisfies and
// which entries nothing satisfies, and why.

#include <CLI/CLI.hpp>
#include <string>

namespace touchline::apps {

struct DevicesArgs {
  std::string board_file;
};

CLI::App* add_devices_command(CLI::App& app, DevicesArgs& args);
// Exit status: 0 listed (and, with a board, every entry is satisfied); 1 libusb failed, or
// a board entry is not satisfied. Board errors are thrown as BoardError (exit 2).
int run_devices_command(const DevicesArgs& args);

}  // namespace touchline::apps
