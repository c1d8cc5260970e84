#pragma once
// `touchline calibrate camera`: the camera matrix and OpenCV's distortion coefficients
// from PGM/PPM views of a chessboard (vision/camera_calibration), written as a camera TOML.
// `touchline calibrate ibdms`: the AVBSLS view angles and D_OP from an object's lengths in
// pixels at known distances (vision/ibdms).
// `touchline calibrate avbsls`: the same, and the eq 18-20 tables, for a board's simulated
// head camera, measured through its rendered view (boards/avbsls_calibration.hpp).
// `touchline calibrate omni`: the omnidirectional camera's pixel radius to floor distance,
// each form fitted to measured samples and scored held out (vision/radial_distance_fit).

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

namespace touchline::apps {

struct CalibrateArgs {
  std::string images;
  std::string pattern = "chessboard:9x6";
  double square_m = 0.025;
  std::string out = "camera.toml";
  bool k3 = false;
  // ibdms
  std::string samples;
  std::string frame = "320x240";
  double width_cm = 20.0;   // D_SH: a kid-size pole's diameter
  double height_cm = 60.0;  // D_SV: its three segments
  std::string ibdms_out;
  // avbsls
  std::string avbsls_board;
  std::string avbsls_out;
  std::uint64_t avbsls_seed = 1;
  // omni
  std::string omni_samples;
  std::string omni_board;        // a board whose omni camera's mirror model is the nominal one
  int max_degree = 5;
  double tolerance_px = 2.0;
  std::string omni_out;
};

struct CalibrateCommands {
  CLI::App* camera = nullptr;
  CLI::App* ibdms = nullptr;
  CLI::App* omni = nullptr;
  CLI::App* avbsls = nullptr;
};

void add_calibrate_commands(CLI::App& app, CalibrateArgs& args, CalibrateCommands& commands);
bool calibrate_command_chosen(const CalibrateCommands& commands);
// Exit status: 0 done, 1 the calibration failed (too few views or samples, unreadable
// input), 2 a usage error.
int run_calibrate_command(const CalibrateArgs& args, const CalibrateCommands& commands);

}  // namespace touchline::apps
