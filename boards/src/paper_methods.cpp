#include "paper_methods.hpp"

#include <stdexcept>

#include "touchline/boards/diagnostics.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/localization/sauro_method.hpp"

namespace touchline::boards {

namespace {
[[noreturn]] void refuse(const Board& board, const std::string& message, const std::string& hint = {}) {
  throw BoardError({Diagnostic{board.file, board.localization.position("compare"), message, hint}});
}

// SAURO (paper 002): the head camera's beacon spots and the compass, each spot matched by the
// fused estimate's prediction (localization/sauro_method.hpp).
std::unique_ptr<localization::PaperMethod> make_sauro(const Board& board) {
  const auto& field = board.field.model;
  if (field.beacons.size() < 2) {
    refuse(board, "compare sauro: the method needs at least two beacons, and the field '" + field.name + "' has " +
                      std::to_string(field.beacons.size()));
  }
  const auto* camera = board.device("head_camera");
  if (camera == nullptr || board.task("camera") == nullptr || board.task("compass") == nullptr) {
    refuse(board, "compare sauro: the method needs a head_camera with a 'camera' task and a 'compass' task",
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
    refuse(board, std::string("compare sauro: ") + e.what());
  }
}
}  // namespace

const std::vector<std::string>& paper_method_names() {
  static const std::vector<std::string> names = {"sauro"};
  return names;
}

std::unique_ptr<localization::PaperMethod> make_paper_method(const Board& board, const std::string& name) {
  if (name == "sauro") return make_sauro(board);
  throw BoardError({Diagnostic{board.file, board.localization.position("compare"),
                               "compare: no paper method is called '" + name + "'", {}}});
}

}  // namespace touchline::boards
