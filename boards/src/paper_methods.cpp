#include "paper_methods.hpp"

#include <filesystem>
#include <stdexcept>

#include "ersow_config.hpp"
#include "touchline/boards/diagnostics.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/localization/avbsls_method.hpp"

namespace touchline::boards {

namespace {

[[noreturn]] void refuse(const Board& board, const std::string& key, const std::string& what) {
  throw BoardError({Diagnostic{board.file, board.localization.position(key), what, {}}});
}

// AVBSLS (paper 000): the calibration file of the head camera (`touchline calibrate
// avbsls`), the heading it is given and the noise of its inputs.
std::unique_ptr<localization::PaperMethod> make_avbsls(const Board& board) {
  const ParamSet& l = board.localization;
  const auto* camera = board.device("head_camera");
  if (camera == nullptr) refuse(board, "compare", "compare avbsls: the method reads the head camera's poles; the board has no head_camera");
  if (!l.has("avbsls_calibration") || l.string("avbsls_calibration").empty()) {
    refuse(board, "compare",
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
    refuse(board, "avbsls_calibration", std::string("avbsls_calibration: ") + e.what());
  } catch (const std::invalid_argument& e) {
    refuse(board, "avbsls_calibration", std::string("avbsls_calibration: ") + e.what());
  }
}

}  // namespace

const std::vector<std::string>& paper_method_names() {
  static const std::vector<std::string> names = {"avbsls", "ersow"};
  return names;
}

std::unique_ptr<localization::PaperMethod> make_paper_method(const Board& board, const std::string& name) {
  if (name == "avbsls") return make_avbsls(board);
  if (name == "ersow") return make_ersow_method(board);
  refuse(board, "compare", "compare: no paper method is called '" + name + "'");
}

}  // namespace touchline::boards
