#include "calibrate_command.hpp"

#include "exit_status.hpp"

#include <fstream>
#include <iostream>

#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <optional>
#include <vector>

#include "touchline/boards/avbsls_calibration.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/omni_camera.hpp"
#include "touchline/boards/robot.hpp"
#include "touchline/vision/camera_calibration.hpp"
#include "touchline/vision/ibdms.hpp"
#include "touchline/vision/radial_distance_fit.hpp"

namespace touchline::apps {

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

  c.ibdms = calibrate->add_subcommand(
      "ibdms", "AVBSLS intrinsic parameters (view angles, D_OP; eqs 3-7, 21-23) from lengths at known distances");
  c.ibdms->add_option("--samples", a.samples, "CSV: header distance_cm,f_h,f_v, a line per distance (pixels)")
      ->required()
      ->check(CLI::ExistingFile);
  c.ibdms->add_option("--frame", a.frame, "The frame's size WxH: F_H(max) x F_V(max)")->capture_default_str();
  c.ibdms->add_option("--width-cm", a.width_cm, "The object's width, D_SH (cm)")->capture_default_str();
  c.ibdms->add_option("--height-cm", a.height_cm, "The object's height, D_SV (cm)")->capture_default_str();
  c.ibdms->add_option("--out", a.ibdms_out, "Also write the parameters as TOML");

  c.avbsls = calibrate->add_subcommand(
      "avbsls", "AVBSLS calibration of a board's simulated head camera: IBDMS (eqs 3-11, 21-23) and the eq 18-20 "
                "tables, the pole measured at known distances and angles through the rendered view");
  c.avbsls->add_option("--board", a.avbsls_board, "The board file (its head_camera's backend must be sim)")
      ->required()
      ->check(CLI::ExistingFile);
  c.avbsls->add_option("--out", a.avbsls_out, "The calibration TOML to write ([localization] avbsls_calibration)")
      ->required();
  c.avbsls->add_option("--seed", a.avbsls_seed, "The camera noise's seed")->capture_default_str();

  c.omni = calibrate->add_subcommand(
      "omni", "Omni camera pixel radius to floor distance: linear (ERSOW eq. 3), polynomial, exponential and mirror-model "
              "fits, each with its held-out RMSE");
  c.omni->add_option("--samples", a.omni_samples, "CSV: header radius_px,distance_m, a line per measured feature")
      ->required()
      ->check(CLI::ExistingFile);
  c.omni->add_option("--board", a.omni_board,
                     "A board file whose omni_camera's mirror is the nominal model (enables the model fits)")
      ->check(CLI::ExistingFile);
  c.omni->add_option("--max-degree", a.max_degree, "The polynomial's highest degree tried (2-7)")->capture_default_str();
  c.omni->add_option("--tolerance-px", a.tolerance_px,
                     "How much nearer the centre a farther sample may be seen (noise) before the data count as "
                     "not monotone")
      ->capture_default_str();
  c.omni->add_option("--out", a.omni_out, "Also write the chosen fit as TOML");
}

bool calibrate_command_chosen(const CalibrateCommands& c) {
  return (c.camera != nullptr && c.camera->parsed()) || (c.ibdms != nullptr && c.ibdms->parsed()) ||
         (c.avbsls != nullptr && c.avbsls->parsed()) ||
         (c.omni != nullptr && c.omni->parsed());
}

namespace {
int run_ibdms(const CalibrateArgs& a) {
  int w = 0, h = 0;
  char x = 0;
  if (std::sscanf(a.frame.c_str(), "%d%c%d", &w, &x, &h) != 3 || x != 'x' || w <= 0 || h <= 0)
    return fail("--frame '" + a.frame + "': expected WxH, e.g. 320x240", kUsage);
  if (!(a.width_cm > 0.0) || !(a.height_cm > 0.0)) return fail("--width-cm and --height-cm must be positive", kUsage);
  vision::IbdmsSamples samples;
  try {
    samples = vision::read_ibdms_samples(a.samples);
  } catch (const std::exception& e) {
    return fail(e.what(), kFailure);
  }
  struct Axis {
    const char* name;
    std::optional<vision::IbdmsAxis> paper, fit;
  };
  Axis axes[2] = {{"horizontal (F_H)", {}, {}}, {"vertical (F_V)", {}, {}}};
  const std::vector<vision::IbdmsSample>* lists[2] = {&samples.horizontal, &samples.vertical};
  const double frame[2] = {static_cast<double>(w), static_cast<double>(h)};
  const double size[2] = {a.width_cm, a.height_cm};
  constexpr double kDeg = 180.0 / std::numbers::pi;
  for (int i = 0; i < 2; ++i) {
    if (lists[i]->size() < 2) {
      std::cout << axes[i].name << ": " << lists[i]->size() << " sample(s), two are needed: skipped\n";
      continue;
    }
    try {
      axes[i].paper = vision::ibdms_axis(*lists[i], frame[i], size[i]);
      axes[i].fit = vision::ibdms_axis_fit(*lists[i], frame[i], size[i]);
    } catch (const std::invalid_argument& e) {
      return fail(a.samples + ": " + axes[i].name + ": " + e.what(), kFailure);
    }
    std::printf("%s, %zu samples:\n  eqs 21-23 (pair averages): cot(theta/2) %.4f, theta %.3f deg, D_OP %.2f cm\n"
                "  least-squares line:        cot(theta/2) %.4f, theta %.3f deg, D_OP %.2f cm\n",
                axes[i].name, lists[i]->size(), axes[i].paper->cot_half_angle, axes[i].paper->angle_rad * kDeg,
                axes[i].paper->d_op_cm, axes[i].fit->cot_half_angle, axes[i].fit->angle_rad * kDeg, axes[i].fit->d_op_cm);
  }
  if (!axes[0].paper && !axes[1].paper) return fail(a.samples + ": no axis has two samples", kFailure);
  double d_op = 0.0;
  int n = 0;
  for (const auto& ax : axes)
    if (ax.paper) {
      d_op += ax.paper->d_op_cm;
      ++n;
    }
  d_op /= n;
  std::printf("D_OP (eq 7, mean of the axes) %.2f cm\n", d_op);
  if (!a.ibdms_out.empty()) {
    std::ofstream out(a.ibdms_out);
    out << "# Written by `touchline calibrate ibdms` from " << a.samples << " (AVBSLS eqs 3-7, 21-23).\n[ibdms]\n"
        << "frame = [" << w << ", " << h << "]\nwidth_cm = " << a.width_cm << "\nheight_cm = " << a.height_cm << '\n';
    if (axes[0].paper) out << "cot_half_theta_h = " << axes[0].paper->cot_half_angle << '\n';
    if (axes[1].paper) out << "cot_half_theta_v = " << axes[1].paper->cot_half_angle << '\n';
    out << "d_op_cm = " << d_op << '\n';
    out << "# The least-squares line through all samples (less sensitive to each length's pixel error):\n";
    if (axes[0].fit) out << "fit_cot_half_theta_h = " << axes[0].fit->cot_half_angle << "\nfit_d_op_h_cm = " << axes[0].fit->d_op_cm << '\n';
    if (axes[1].fit) out << "fit_cot_half_theta_v = " << axes[1].fit->cot_half_angle << "\nfit_d_op_v_cm = " << axes[1].fit->d_op_cm << '\n';
    if (!out) return fail(a.ibdms_out + ": cannot write", kFailure);
    std::cout << "wrote " << a.ibdms_out << '\n';
  }
  return kOk;
}
int run_omni(const CalibrateArgs& a) {
  std::vector<vision::RadialSample> samples;
  try {
    samples = vision::read_radial_samples(a.omni_samples);
  } catch (const std::exception& e) {
    return fail(e.what(), kFailure);
  }
  std::shared_ptr<const vision::OmniGroundModel> nominal;
  if (!a.omni_board.empty()) {
    try {
      const auto model = boards::omni_camera_model(boards::load_board(a.omni_board));
      nominal = std::make_shared<const vision::OmniGroundModel>(model.intrinsics, model.viewpoint_height_m);
    } catch (const std::exception& e) {
      return fail(e.what(), kUsage);
    }
  }
  std::optional<vision::RadialDistanceFit> fit;
  try {
    fit = vision::RadialDistanceFit::fit(samples, {.max_polynomial_degree = a.max_degree, .radius_tolerance_px = a.tolerance_px},
                                         nominal);
  } catch (const std::invalid_argument& e) {
    return fail(a.omni_samples + ": " + e.what(), kFailure);
  }
  std::printf("%zu samples; held out by distance (each distance's samples predicted from the others):\n", samples.size());
  for (const auto& c : fit->curves()) {
    std::printf("  %-19s held-out RMSE %.4f m (max %.4f m), fit RMSE %.4f m   %s\n",
                std::string(vision::radial_form_name(c.form)).c_str(), c.heldout_rmse_m, c.heldout_max_m, c.fit_rmse_m,
                c.describe().c_str());
  }
  for (const auto& s : fit->skipped()) std::printf("  skipped %s\n", s.c_str());
  const auto& best = fit->best();
  std::printf("best: %s, held-out RMSE %.4f m, for radii %.2f to %.2f px\n",
              std::string(vision::radial_form_name(best.form)).c_str(), best.heldout_rmse_m, best.min_radius_px,
              best.max_radius_px);
  if (!a.omni_out.empty()) {
    std::ofstream out(a.omni_out);
    out << vision::radial_fit_toml(*fit, "Written by `touchline calibrate omni` from " + a.omni_samples + " (" +
                                             std::to_string(samples.size()) + " samples" +
                                             (a.omni_board.empty() ? "" : ", nominal mirror from " + a.omni_board) +
                                             ").");
    if (!out) return fail(a.omni_out + ": cannot write", kFailure);
    std::cout << "wrote " << a.omni_out << '\n';
  }
  return kOk;
}
}  // namespace

namespace {
int run_avbsls(const CalibrateArgs& a) {
  boards::AvbslsCalibration c;
  try {
    const auto board = boards::load_board(a.avbsls_board);
    boards::AvbslsCalibrationConfig config;
    config.seed = a.avbsls_seed;
    c = boards::calibrate_avbsls(board, config);
  } catch (const boards::BoardError& e) {
    return fail(e.what(), kFailure);
  } catch (const boards::RunError& e) {
    return fail(e.what(), kFailure);
  }
  constexpr double kDeg = 180.0 / std::numbers::pi;
  std::printf("IBDMS, %zu F_H and %zu F_V samples:\n  eqs 21-23: theta_H %.3f deg, theta_V %.3f deg, D_OP %.2f cm\n"
              "  least squares: theta_H %.3f deg (D_OP %.2f cm), theta_V %.3f deg (D_OP %.2f cm)\n",
              c.horizontal.size(), c.vertical.size(), c.pairs_h.angle_rad * kDeg, c.pairs_v.angle_rad * kDeg, c.d_op_cm,
              c.fit_h.angle_rad * kDeg, c.fit_h.d_op_cm, c.fit_v.angle_rad * kDeg, c.fit_v.d_op_cm);
  std::printf("eq 20: %zu angles, X_C %.1f to %.1f px; eq 18: %zu points; eq 19: %zu points\n", c.pan_offset.size(),
              c.pan_offset.front()[0], c.pan_offset.back()[0], c.f_h_scale.size(), c.f_v_scale.size());
  std::ofstream out(a.avbsls_out);
  out << boards::avbsls_calibration_toml(c, a.avbsls_board);
  if (!out) return fail(a.avbsls_out + ": cannot write", kFailure);
  std::cout << "wrote " << a.avbsls_out << '\n';
  return kOk;
}
}  // namespace

int run_calibrate_command(const CalibrateArgs& a, const CalibrateCommands& commands) {
  if (commands.ibdms != nullptr && commands.ibdms->parsed()) return run_ibdms(a);
  if (commands.avbsls != nullptr && commands.avbsls->parsed()) return run_avbsls(a);
  if (commands.omni != nullptr && commands.omni->parsed()) return run_omni(a);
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
