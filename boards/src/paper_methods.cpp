#include "paper_methods.hpp"

#include <filesystem>
#include <stdexcept>

#include "ersow_config.hpp"
#include "touchline/boards/diagnostics.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/localization/avbsls_method.hpp"
#include "touchline/localization/sanbot_method.hpp"
#include "touchline/localization/sauro_method.hpp"
#include "touchline/boards/vision_config.hpp"

namespace touchline::boards {

namespace {

// AVBSLS (paper 000): the calibration file of the head camera (`touchline calibrate
// avbsls`), the heading it is given and the noise of its inputs.
std::unique_ptr<localization::PaperMethod> make_avbsls(const Board& board) {
  const ParamSet& l = board.localization;
  const auto* camera = board.device("head_camera");
  if (camera == nullptr) refuse_method(board, "compare", "compare avbsls: the method reads the head camera's poles; the board has no head_camera");
  if (!l.has("avbsls_calibration") || l.string("avbsls_calibration").empty()) {
    refuse_method(board, "compare",
           "compare avbsls: the method needs its camera's calibration: give avbsls_calibration = \"<file>.toml\" "
           "(written by `touchline calibrate avbsls`)");
  }
  const auto path = std::filesystem::path(board.file).parent_path() / l.string("avbsls_calibration");
  const auto lines = l.string("avbsls_ibdms") == "least_squares" ? localization::IbdmsLines::least_squares
                                                                  : localization::IbdmsLines::pair_averages;
  try {
    localization::Avbsls avbsls(localization::load_avbsls_tables(path),
                                localization::load_avbsls_camera(path, lines, camera->role_params.number("mount_forward_m")),
                                {l.number("avbsls_length_std_px"), l.number("avbsls_x_c_std_px"),
                                 hal::deg_to_rad(l.number("avbsls_pan_std_deg"))});
    localization::AvbslsMethodConfig c;
    c.heading = l.string("avbsls_heading") == "estimate" ? localization::AvbslsMethodConfig::Heading::estimate
                                                         : localization::AvbslsMethodConfig::Heading::compass;
    c.compass_offset_rad = hal::deg_to_rad(l.number("compass_offset_deg"));
    c.compass_min_std_rad = hal::deg_to_rad(l.number("compass_min_std_deg"));
    c.max_turn_rate_rad_s = hal::deg_to_rad(l.number("avbsls_max_turn_deg_s"));
    return std::make_unique<localization::AvbslsMethod>(std::move(avbsls), board.field.model, c);
  } catch (const std::runtime_error& e) {  // the file's own message: file:line: what
    refuse_method(board, "avbsls_calibration", std::string("avbsls_calibration: ") + e.what());
  } catch (const std::invalid_argument& e) {
    refuse_method(board, "avbsls_calibration", std::string("avbsls_calibration: ") + e.what());
  }
}

// SAURO (paper 002): the head camera's beacon spots and the compass, each spot matched by the
// fused estimate's prediction (localization/sauro_method.hpp).
std::unique_ptr<localization::PaperMethod> make_sauro(const Board& board) {
  const auto& field = board.field.model;
  if (field.beacons.size() < 2) {
    refuse_method(board, "compare", "compare sauro: the method needs at least two beacons, and the field '" + field.name + "' has " +
                      std::to_string(field.beacons.size()));
  }
  const auto* camera = board.device("head_camera");
  if (camera == nullptr || board.task("camera") == nullptr || board.task("compass") == nullptr) {
    refuse_method(board, "compare", "compare sauro: the method needs a head_camera with a 'camera' task and a 'compass' task",
           "add them, or remove \"sauro\" from compare");
  }
  const ParamSet& l = board.localization;
  std::vector<Eigen::Vector2d> beacons;
  for (const auto& b : field.beacons) beacons.emplace_back(b.position[0], b.position[1]);
  localization::SauroMethodConfig c;
  c.beacons = beacons;
  c.camera_forward_m = camera->role_params.number("mount_forward_m");
  c.bearing_std_rad = hal::deg_to_rad(l.number("sauro_bearing_std_deg"));
  c.compass_std_rad = hal::deg_to_rad(l.number("sauro_compass_std_deg"));
  c.compass_offset_rad = hal::deg_to_rad(l.number("compass_offset_deg"));
  c.gate_sigmas = l.number("sauro_gate_sigmas");
  c.solver = l.string("sauro_solver") == "least_squares" ? localization::SauroSolver::least_squares
                                                         : localization::SauroSolver::ellipse;
  try {
    return std::make_unique<localization::SauroMethod>(c);
  } catch (const std::invalid_argument& e) {
    refuse_method(board, "compare", std::string("compare sauro: ") + e.what());
  }
}

// SanBot (paper 003): the front camera's codes, read where the omni camera's candidates are
// (the front_camera and omni_candidates tasks), each checked against the field's own.
std::unique_ptr<localization::PaperMethod> make_sanbot(const Board& board) {
  if (board.field.model.coded_landmarks.empty()) {
    refuse_method(board, "compare", "compare sanbot: the method reads coded landmarks, and the field '" + board.field.model.name +
                                 "' has none");
  }
  if (board.device("front_camera") == nullptr || board.task("front_camera") == nullptr ||
      board.task("omni_candidates") == nullptr) {
    refuse_method(board, "compare",
           "compare sanbot: the method needs a front_camera with a 'front_camera' task and an omni_camera with an "
           "'omni_candidates' task (the front camera reads where the omni camera finds candidates)",
           "add them, or remove \"sanbot\" from compare");
  }
  const ParamSet& l = board.localization;
  localization::SanbotMethodConfig c;
  c.front = vision_camera(board, "front_camera");
  c.measure = l.string("sanbot_measure") == "width" ? localization::SanbotMethodConfig::Measure::width
                                                    : localization::SanbotMethodConfig::Measure::edges;
  c.range_std_m = l.number("sanbot_range_std_m");
  c.orientation_std_rad = hal::deg_to_rad(l.number("sanbot_orientation_std_deg"));
  c.bearing_std_rad = hal::deg_to_rad(l.number("sanbot_bearing_std_deg"));
  c.max_code_offset_m = l.number("sanbot_max_code_offset_m");
  try {
    return std::make_unique<localization::SanbotMethod>(board.field.model, c);
  } catch (const std::invalid_argument& e) {
    refuse_method(board, "compare", std::string("compare sanbot: ") + e.what());
  }
}
}  // namespace

void refuse_method(const Board& board, const std::string& key, const std::string& what, const std::string& hint) {
  throw BoardError({Diagnostic{board.file, board.localization.position(key), what, hint}});
}

const std::vector<std::string>& paper_method_names() {
  static const std::vector<std::string> names = {"avbsls", "ersow", "sanbot", "sauro"};
  return names;
}

std::unique_ptr<localization::PaperMethod> make_paper_method(const Board& board, const std::string& name) {
  if (name == "avbsls") return make_avbsls(board);
  if (name == "sauro") return make_sauro(board);
  if (name == "ersow") return make_ersow_method(board);
  if (name == "sanbot") return make_sanbot(board);
  refuse_method(board, "compare", "compare: no paper method is called '" + name + "'");
}

}  // namespace touchline::boards
