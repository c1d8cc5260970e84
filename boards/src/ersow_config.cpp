#include "ersow_config.hpp"

#include "paper_methods.hpp"

#include <filesystem>
#include <stdexcept>

#include "touchline/boards/omni_camera.hpp"
#include "touchline/vision/omni_ground_model.hpp"
#include "touchline/vision/radial_distance_fit.hpp"

namespace touchline::boards {

namespace {

const std::vector<std::string> kRanges = {"mirror", "linear", "polynomial", "exponential", "model_height",
                                          "model_height_scale", "best"};

// A distance model that owns what it reads from.
class MirrorRange final : public localization::RadialRange {
 public:
  explicit MirrorRange(const OmniCameraModel& m) : model_(m.intrinsics, m.viewpoint_height_m), range_(model_) {}
  std::optional<double> distance_m(double r) const override { return range_.distance_m(r); }

 private:
  vision::OmniGroundModel model_;
  localization::MirrorRadialRange range_;
};

class CurveRange final : public localization::RadialRange {
 public:
  explicit CurveRange(vision::RadialCurve curve) : curve_(std::move(curve)), range_(curve_) {}
  std::optional<double> distance_m(double r) const override { return range_.distance_m(r); }
  const vision::RadialCurve& curve() const { return curve_; }

 private:
  vision::RadialCurve curve_;
  localization::CurveRadialRange range_;
};

}  // namespace

const std::vector<ParamSpec>& ersow_localization_keys() {
  static const std::vector<ParamSpec> keys = {
      optional_string("ersow_range", "mirror",
                      "compare ersow: the pixel radius to floor distance (eq. 3): mirror (the omni camera's own "
                      "model, exact), or a form of ersow_range_file: linear (the paper's eq. 3), polynomial, "
                      "exponential, model_height, model_height_scale, best",
                      kRanges),
      optional_string("ersow_range_file", "",
                      "compare ersow: the fits `touchline calibrate omni --out` wrote, relative to the board file"),
      ParamSpec{"ersow_range_std_m", ParamType::number, false, std::nullopt, 0.0, 10.0, 0, {},
                "compare ersow: the distance model's own error per corner (default: the form's held-out RMSE in "
                "ersow_range_file; 0 with the mirror)"},
      optional_number("ersow_pixel_std_px", 1.0, 0.01, 100.0,
                      "compare ersow: an L corner's pixel error in the omni image, each of u and v"),
      optional_number("ersow_gate_m", 0.5, 0.01, 20.0,
                      "compare ersow: a seen corner is the field's L corner predicted within this of it, if only one is"),
      ParamSpec{"ersow_static_area", ParamType::number_array, false, std::nullopt, -1000.0, 1000.0, 4, {},
                "compare ersow: the paper's static fixes (Table III) are scored at stops where the robot is in "
                "[x_min, x_max, y_min, y_max] (default: every stop)"},
  };
  return keys;
}

void check_ersow(const Board& board, Diagnostics& d) {
  const ParamSet& l = board.localization;
  const auto& compare = l.strings("compare");
  if (std::find(compare.begin(), compare.end(), "ersow") == compare.end()) return;
  if (board.task("omni_camera") == nullptr) {
    d.error(board.file, l.position("compare"),
            "the ERSOW method fixes from the omni camera task's L corners, but [executive.tasks] has no "
            "'omni_camera' task",
            "add omni_camera = { divisor = 40, offset = 5, thread = \"own\" }, or remove \"ersow\" from compare");
  }
  if (l.string("ersow_range") != "mirror" && l.string("ersow_range_file").empty()) {
    d.error(board.file, l.position("ersow_range"),
            "ersow_range '" + l.string("ersow_range") + "' is a fitted form, but ersow_range_file is empty",
            "set ersow_range_file to what `touchline calibrate omni --out` wrote, or ersow_range = \"mirror\"");
  }
  if (l.has("ersow_static_area")) {
    const auto& a = l.numbers("ersow_static_area");
    if (a.size() == 4 && !(a[0] < a[1] && a[2] < a[3])) {
      d.error(board.file, l.position("ersow_static_area"), "ersow_static_area: expected x_min < x_max and y_min < y_max",
              "e.g. [6.75, 9.0, -3.25, 3.25], the east penalty area");
    }
  }
}

std::unique_ptr<localization::ErsowMethod> make_ersow_method(const Board& board) {
  const ParamSet& l = board.localization;
  OmniCameraModel camera;
  try {
    camera = omni_camera_model(board);
  } catch (const std::invalid_argument& e) {
    refuse_method(board, "compare", e.what());
  }
  localization::ErsowMethodConfig config;
  config.pixel_std_px = l.number("ersow_pixel_std_px");
  config.gate_m = l.number("ersow_gate_m");
  std::shared_ptr<const localization::RadialRange> range;
  double model_std = 0.0;
  const std::string& form = l.string("ersow_range");
  if (form == "mirror") {
    range = std::make_shared<const MirrorRange>(camera);
  } else {
    const auto file = std::filesystem::path(board.file).parent_path() / l.string("ersow_range_file");
    try {
      auto nominal = std::make_shared<const vision::OmniGroundModel>(camera.intrinsics, camera.viewpoint_height_m);
      auto curve = std::make_shared<const CurveRange>(vision::read_radial_curve(file, form, std::move(nominal)));
      model_std = curve->curve().heldout_rmse_m;
      range = std::move(curve);
    } catch (const std::exception& e) {
      refuse_method(board, "ersow_range_file", e.what());
    }
  }
  config.fix.range_model_std_m = l.has("ersow_range_std_m") ? l.number("ersow_range_std_m") : model_std;
  try {
    return std::make_unique<localization::ErsowMethod>(board.field.model, std::move(range), config);
  } catch (const std::invalid_argument& e) {
    refuse_method(board, "compare", e.what());
  }
}

std::optional<std::array<double, 4>> ersow_static_area(const Board& board) {
  if (!board.localization.has("ersow_static_area")) return std::nullopt;
  const auto& a = board.localization.numbers("ersow_static_area");
  if (a.size() != 4) return std::nullopt;
  return std::array<double, 4>{a[0], a[1], a[2], a[3]};
}

}  // namespace touchline::boards
