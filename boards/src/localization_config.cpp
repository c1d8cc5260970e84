#include "touchline/boards/localization_config.hpp"

#include <algorithm>
#include <stdexcept>

#include "touchline/boards/vision_config.hpp"
#include "ersow_config.hpp"
#include "paper_methods.hpp"
#include "touchline/hal/geometry.hpp"

namespace touchline::boards {

namespace {
std::vector<std::string> compare_names() {
  std::vector<std::string> names = {"ballblaster"};
  for (const auto& n : paper_method_names()) names.push_back(n);
  return names;
}

// Each paper method's own keys after the filter's.
std::vector<ParamSpec> with_paper_method_keys(std::vector<ParamSpec> keys) {
  for (const auto& k : ersow_localization_keys()) keys.push_back(k);
  return keys;
}

}  // namespace

const std::vector<ParamSpec>& localization_keys() {
  static const std::vector<ParamSpec> keys = with_paper_method_keys({
      optional_string("method", "odometry",
                      "how the robot knows where it is: odometry (dead reckoning alone), fused (the fusing filter "
                      "of odometry, compass and the camera's goal corners) or multi_hypothesis (up to 12 such "
                      "filters, started again from goal-pair fixes when the robot is carried away; "
                      "docs/localization.md)",
                      {"odometry", "fused", "multi_hypothesis"}),
      optional_number("odometry_k", 0.0005, 0.0, 10.0,
                      "odometry error growth k, metres of wheel-travel variance per metre (see wheel_odometry.hpp)"),
      optional_integer("step_ms", 20, 1, 200,
                       "fused: the odometry steps the filter predicts with; its history holds 32 of them, the "
                       "oldest measurement it can still apply"),
      ParamSpec{"start_std", ParamType::number_array, false, ParamValue(std::vector<double>{0.05, 0.05, 5.0}), 0.0,
                1000.0, 3, {}, "fused: the start pose's standard deviations [x_m, y_m, theta_deg]"},
      optional_integer("widen_after_gated", 0, 0, 100000,
                       "fused: after this many measurements of the position gated in a row, widen the covariance "
                       "(by 0.3 m and 0.2 rad) so that the landmarks are let in again: a robot pushed or pushing "
                       "while its wheels turn is lost, not sure (0: never)"),
      optional_boolean("compass", true, "fused: use the compass task's headings, when the board has one"),
      optional_number("compass_offset_deg", 0.0, -360.0, 360.0,
                      "fused: what the compass reads when the robot faces the field's +x axis"),
      optional_number("compass_min_std_deg", 0.0, 0.0, 180.0,
                      "fused: the compass's standard deviation is taken as at least this (its bias and the motors' "
                      "disturbance are not in its own noise figure)"),
      optional_boolean("goal_corners", true, "fused: use the goal corners the camera task finds"),
      optional_number("corner_range_rel_std", 0.05, 1e-4, 1.0,
                      "fused: a goal corner's range standard deviation, as a share of the range"),
      optional_number("corner_range_min_std_m", 0.02, 0.0, 10.0, "fused: ... and at least this"),
      optional_number("corner_bearing_std_deg", 1.0, 0.01, 90.0, "fused: a goal corner's bearing standard deviation"),
      optional_boolean("poles", true, "fused: use the bearings of the landmark poles the camera task finds whole"),
      optional_number("pole_bearing_std_deg", 1.0, 0.01, 90.0, "fused: a pole's bearing standard deviation"),
      optional_boolean("candidates", false,
                       "fused: take the omni_candidates task's candidates as bearings of the field's coded landmarks, "
                       "each matched by its predicted bearing (SanBot sec. 4.3)"),
      optional_number("candidate_bearing_std_deg", 1.0, 0.01, 90.0,
                      "fused: a candidate's bearing standard deviation (the paper's Table 1: about 1 degree)"),
      optional_number("candidate_gate_deg", 4.0, 0.1, 90.0,
                      "fused: a candidate matches the one code predicted within this bearing, or none"),
      ParamSpec{"compare", ParamType::string_array, false, ParamValue(std::vector<std::string>{}), std::nullopt,
                std::nullopt, 0, compare_names(),
                "fused: paper methods to run on the same inputs and score beside it (ballblaster: the Ball Blaster "
                "report's EKF, for a differential drive with a camera task; the others: each paper's own fix, "
                "docs/localization.md)"},
      ParamSpec{"fuse", ParamType::string_array, false, ParamValue(std::vector<std::string>{}), std::nullopt,
                std::nullopt, 0, {},
                "fused: compared paper methods whose fixes the fusing filter also takes, as pose measurements"},
      optional_number("corner_pixel_std_px", 2.0, 0.0, 100.0,
                      "compare ballblaster: a goal corner's pixel error, carried through the triangulation"),
      optional_string("avbsls_calibration", "",
                      "compare avbsls: the head camera's calibration file (IBDMS, eqs 18-20), relative to the board "
                      "file; `touchline calibrate avbsls` writes one for a simulated camera"),
      optional_string("avbsls_ibdms", "pair_averages",
                      "compare avbsls: the IBDMS lines of the file: the paper's averages of consecutive pairs (eqs "
                      "21-23) or the least-squares lines through all samples",
                      {"pair_averages", "least_squares"}),
      optional_string("avbsls_heading", "compass",
                      "compare avbsls: the heading eq 17 is given: the compass's newest sample (the method alone) or "
                      "the fused estimate's",
                      {"compass", "estimate"}),
      optional_number("avbsls_length_std_px", 0.5, 1e-3, 100.0, "compare avbsls: F_H and F_V's pixel noise"),
      optional_number("avbsls_x_c_std_px", 0.5, 1e-3, 100.0, "compare avbsls: X_C's pixel noise"),
      optional_number("avbsls_pan_std_deg", 0.3, 1e-3, 90.0, "compare avbsls: the pan angle's noise"),
      optional_number("avbsls_max_turn_deg_s", 20.0, 0.0, 1000.0,
                      "compare avbsls: frames exposed while the camera turned faster (head and body) are not measured"),
      optional_string("sauro_solver", "ellipse",
                      "compare sauro: the paper's three-landmark ellipse (sec. 3) or the least-squares pose of "
                      "every matched bearing and the compass",
                      {"ellipse", "least_squares"}),
      optional_number("sauro_bearing_std_deg", 0.05, 0.001, 90.0,
                      "compare sauro: a beacon spot's bearing standard deviation (visual angle and pan)"),
      optional_number("sauro_compass_std_deg", 2.0, 0.01, 90.0,
                      "compare sauro: the compass heading's standard deviation, its bias included"),
      optional_number("sauro_gate_sigmas", 3.0, 0.5, 20.0,
                      "compare sauro: a spot matches a beacon predicted within this many standard deviations "
                      "(of the fused estimate's prediction), and only one"),
      optional_string("sanbot_measure", "edges",
                      "compare sanbot: the code's image measured by its two edges, each placed by eqs. 1 and 3 (exact "
                      "anywhere in the image), or by the paper's eqs. 1-4 with eq. 2's width (exact at its centre only)",
                      {"edges", "width"}),
      optional_number("sanbot_range_std_m", 0.013, 1e-4, 10.0,
                      "compare sanbot: a code's distance standard deviation (the paper's 1.3 cm, sec. 4.2)"),
      optional_number("sanbot_orientation_std_deg", 2.0, 0.01, 90.0,
                      "compare sanbot: a code's viewing-angle standard deviation (the paper's 2 degrees, sec. 4.2)"),
      optional_number("sanbot_bearing_std_deg", 0.1, 0.001, 90.0,
                      "compare sanbot: the bearing of a code's centre in the front camera"),
      optional_number("sanbot_max_code_offset_m", 0.1, 0.0, 100.0,
                      "compare sanbot: a code's payload must put it this close to the field's landmark of its id"),
  });
  return keys;
}

void check_localization(const Board& board, Diagnostics& d) {
  const ParamSet& l = board.localization;
  check_ersow(board, d);
  const auto& compare = l.strings("compare");
  const auto& methods = paper_method_names();
  for (const auto& name : l.strings("fuse")) {
    if (std::find(methods.begin(), methods.end(), name) == methods.end()) {
      std::string known;
      for (const auto& m : methods) known += (known.empty() ? "" : ", ") + m;
      d.error(board.file, l.position("fuse"), "fuse: '" + name + "' is not a paper method",
              known.empty() ? std::string("no paper method fuses yet") : "expected one of " + known);
    } else if (std::find(compare.begin(), compare.end(), name) == compare.end()) {
      d.error(board.file, l.position("fuse"), "fuse names '" + name + "', which compare does not run",
              "add \"" + name + "\" to compare");
    }
  }
  if (!compare.empty() && l.string("method") == "odometry") {
    d.error(board.file, l.position("compare"), "compare runs beside a filter (method fused or multi_hypothesis), but method is '" +
                                                   l.string("method") + "'",
            "set method = \"fused\", or remove compare");
  }
  for (const auto& method : compare) {
    if (method != "ballblaster") continue;
    if (board.task("camera") == nullptr) {
      d.error(board.file, l.position("compare"),
              "the Ball Blaster EKF triangulates the camera task's goal corners, but [executive.tasks] has no 'camera' "
              "task",
              "add camera = { divisor = 10, offset = 4, thread = \"own\" }, or remove \"ballblaster\" from compare");
    }
    const auto* drive = board.device("drive");
    if (drive != nullptr && drive->role_params.string("base") != "differential") {
      d.error(board.file, l.position("compare"),
              "the Ball Blaster EKF predicts from a differential drive's two wheels, but the drive's base is '" +
                  drive->role_params.string("base") + "'",
              "remove \"ballblaster\" from compare");
    }
  }
}

localization::RobotLocalizerConfig robot_localizer_config(const Board& board, const hal::Pose2& start) {
  const ParamSet& l = board.localization;
  localization::RobotLocalizerConfig c;
  const auto& sd = l.numbers("start_std");
  c.start.pose = start;
  const double st = hal::deg_to_rad(sd[2]);
  c.start.covariance = {sd[0] * sd[0], 0.0, 0.0, 0.0, sd[1] * sd[1], 0.0, 0.0, 0.0, st * st};
  c.multi_hypothesis = l.string("method") == "multi_hypothesis";
  c.filter.widen_after_gated = static_cast<std::uint32_t>(l.integer("widen_after_gated"));
  c.use_compass = l.boolean("compass");
  c.compass_offset_rad = hal::deg_to_rad(l.number("compass_offset_deg"));
  c.compass_min_std_rad = hal::deg_to_rad(l.number("compass_min_std_deg"));
  c.use_goal_corners = l.boolean("goal_corners");
  c.corner_range_rel_std = l.number("corner_range_rel_std");
  c.corner_range_min_std_m = l.number("corner_range_min_std_m");
  c.corner_bearing_std_rad = hal::deg_to_rad(l.number("corner_bearing_std_deg"));
  c.use_poles = l.boolean("poles");
  c.use_candidates = l.boolean("candidates");
  c.candidate_bearing_std_rad = hal::deg_to_rad(l.number("candidate_bearing_std_deg"));
  c.candidate_gate_rad = hal::deg_to_rad(l.number("candidate_gate_deg"));
  c.pole_bearing_std_rad = hal::deg_to_rad(l.number("pole_bearing_std_deg"));
  if (const auto* camera = board.device("head_camera")) c.camera_forward_m = camera->role_params.number("mount_forward_m");
  const auto& compare = l.strings("compare");
  if (std::find(compare.begin(), compare.end(), "ballblaster") != compare.end()) {
    localization::RobotLocalizerConfig::BallBlaster b;
    b.ekf.wheel_base_m = board.device("drive")->role_params.number("wheel_base_m");
    b.ekf.k = l.number("odometry_k");  // in metres already
    b.ekf.k_unit_m = 1.0;
    try {
      b.vision = localization::corner_vision(board.field.model, vision_pipeline_config(board, "head_camera"),
                                             l.number("corner_pixel_std_px"), 0.002);
    } catch (const std::invalid_argument& e) {
      throw BoardError({Diagnostic{board.file, l.position("compare"), std::string("compare ballblaster: ") + e.what(),
                                   {}}});
    }
    c.ballblaster = b;
  }
  return c;
}

}  // namespace touchline::boards
