#pragma once
// `touchline calibrate camera`: the camera matrix and OpenCV's distortion coefficients
// from PGM/PPM views of a chessboard (vision/camera_calibration), written as a camera TOML.

#include <CLI/CLI.hpp>
#include <string>

namespace touchline::apps {

struct CalibrateArgs {
  std::string images;
  std::string pattern = "chessboard:9x6";
  double square_m = 0.025;
  std::string out = "camera.toml";
  bool k3 = false;
};

struct CalibrateCommands {
  CLI::App* camera = nullptr;
};

void add_calibrate_commands(CLI::App& app, CalibrateArgs& args, CalibrateCommands& commands);
bool calibrate_command_chosen(const CalibrateCommands& commands);
// Exit status: 0 written, 1 the calibration failed (too few views, unreadable images),
// 2 a usage error.
int run_calibrate_command(const CalibrateArgs& args, const CalibrateCommands& commands);

}  // namespace touchline::apps
