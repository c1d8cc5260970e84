#include "calibrate_command.hpp"

#include <fstream>
#include <iostream>

#include "touchline/vision/camera_calibration.hpp"

namespace touchline::apps {

namespace {
constexpr int kOk = 0;
constexpr int kFailure = 1;
constexpr int kUsage = 2;

int fail(const std::string& message, int code) {
  std::cerr << "touchline: " << message << '\n';
  return code;
}
}  // namespace

void add_calibrate_commands(CLI::App& app, CalibrateArgs& a, CalibrateCommands& c) {
  auto* calibrate = app.add_subcommand("calibrate", "Calibrate a camera");
  calibrate->require_subcommand(1);
  c.camera = calibrate->add_subcommand(
      "camera", "Camera matrix and distortion (k1, k2, p1, p2, k3) from chessboard views; writes a camera TOML");
  c.camera->add_option("--images", a.images, "Directory of PGM/PPM views of the chessboard (P5/P6, 8-bit)")
      ->required()
      ->check(CLI::ExistingDirectory);
  c.camera->add_option("--pattern", a.pattern, "The board: chessboard:COLSxROWS, inner corners")->capture_default_str();
  c.camera->add_option("--square", a.square_m, "Side of one square, metres")->capture_default_str();
  c.camera->add_option("--out", a.out, "The camera TOML to write")->capture_default_str();
  c.camera->add_flag("--k3", a.k3, "Also estimate k3 (by default fixed at 0: few views overfit it)");
}

bool calibrate_command_chosen(const CalibrateCommands& c) { return c.camera != nullptr && c.camera->parsed(); }

int run_calibrate_command(const CalibrateArgs& a, const CalibrateCommands&) {
  vision::ChessboardPattern pattern;
  try {
    pattern = vision::parse_pattern(a.pattern, a.square_m);
  } catch (const std::invalid_argument& e) {
    return fail(e.what(), kUsage);
  }
  vision::CalibrationResult result;
  try {
    result = vision::calibrate_chessboard(a.images, pattern, {.estimate_k3 = a.k3});
  } catch (const std::exception& e) {
    return fail(e.what(), kFailure);
  }
  for (const auto& s : result.skipped) std::cout << "no chessboard found in " << s << ": skipped\n";
  const auto& c = result.camera;
  std::cout << "calibrated from " << result.used.size() << " views, " << c.width << " x " << c.height << '\n'
            << "  fx " << c.fx << "  fy " << c.fy << "  cx " << c.cx << "  cy " << c.cy << '\n'
            << "  k1 " << c.k1 << "  k2 " << c.k2 << "  p1 " << c.p1 << "  p2 " << c.p2 << "  k3 " << c.k3 << '\n'
            << "RMS reprojection error " << result.rms_px << " px\n";
  std::ofstream out(a.out);
  out << vision::camera_toml(result, pattern);
  if (!out) return fail(a.out + ": cannot write", kFailure);
  std::cout << "wrote " << a.out << '\n';
  return kOk;
}

}  // namespace touchline::apps
