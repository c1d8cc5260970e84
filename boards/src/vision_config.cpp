#include "touchline/boards/vision_config.hpp"

#include <algorithm>
#include <filesystem>
#include <optional>
#include <stdexcept>

#include "touchline/field/field.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/vision/camera_calibration.hpp"
#include "touchline/vision/colour_class.hpp"
#include "touchline/vision/pole_detector.hpp"

namespace touchline::boards {

namespace {

const std::vector<std::string> kFeatures = {"ball", "goals", "poles", "beacons"};

std::string hsi_key(const std::string& colour) { return colour + "_hsi"; }

std::filesystem::path beside_board(const Board& board, const std::string& name) {
  return std::filesystem::path(board.file).parent_path() / name;
}

// The named colour a field colour is, as a class; nullopt for an RGB no name has.
std::optional<vision::ColourClass> class_of(const field::Rgb& rgb) {
  for (const auto& name : field::color_names()) {
    if (field::named_color(name) == rgb) return vision::colour_class_named(name);
  }
  return std::nullopt;
}

std::vector<std::string> hsi_colours(const ParamSet& v) {
  std::vector<std::string> out;
  for (const auto& name : field::color_names()) {
    if (v.has(hsi_key(name))) out.push_back(name);
  }
  return out;
}

// The features asked for, or by default what the field has.
std::vector<std::string> features(const Board& board) {
  if (board.vision.has("features")) return board.vision.strings("features");
  const auto& f = board.field.model;
  std::vector<std::string> out = {"ball"};
  if (!f.goals.empty()) out.push_back("goals");
  if (!f.poles.empty()) out.push_back("poles");
  if (!f.beacons.empty()) out.push_back("beacons");
  return out;
}

bool wants(const std::vector<std::string>& features, const char* name) {
  return std::find(features.begin(), features.end(), name) != features.end();
}

std::string grass_colour(const Board& board) {
  const auto& g = board.vision.string("grass_colour");
  if (!g.empty()) return g;
  for (const auto& name : field::color_names()) {
    if (field::named_color(name) == board.field.model.carpet) return name;
  }
  return "green";
}

[[noreturn]] void fail(const Board& board, const std::string& key, const std::string& message,
                       const std::string& hint = {}) {
  Diagnostics d;
  d.error(board.file, board.vision.has(key) ? board.vision.position(key) : SourcePosition{}, message, hint);
  d.throw_if_any();
  throw std::logic_error("unreachable");
}

}  // namespace

const std::vector<ParamSpec>& vision_keys() {
  static const std::vector<ParamSpec> keys = [] {
    std::vector<ParamSpec> k = {
        optional_string("table", "",
                        "the colour table: a file from `touchline vision train`, relative to the board file "
                        "(or give <colour>_hsi boxes instead)"),
        optional_integer("sampling_step", 4, 1, 16, "adaptive sampling's grid, pixels (1: classify every pixel)"),
        optional_integer("filter_min_same", 4, 1, 9, "the 3x3 filter keeps a pixel with this many of its class around"),
        ParamSpec{"features", ParamType::string_array, false, std::nullopt, std::nullopt, std::nullopt, 0, kFeatures,
                  "what to look for (default: the ball, and the goals, poles and beacons the field has)"},
        optional_string("ball_colour", "orange", "the ball's colour", field::color_names()),
        optional_string("grass_colour", "", "the carpet's colour (empty: the field's carpet)"),
        optional_string("wall_colour", "white", "the walls' colour, where goal corners meet them", field::color_names()),
        optional_number("ball_radius_m", 0.021, 0.005, 0.5, "the ball's radius (a golf ball: 0.021)"),
        optional_integer("ball_min_pixels", 12, 1, 1'000'000, "a smaller blob of the ball's colour is noise"),
        optional_integer("goal_min_pixels", 60, 1, 1'000'000, "fewer pixels of a goal's colour are no goal"),
        optional_integer("beacon_threshold", 200, 1, 255, "luma from which a pixel is part of a beacon's spot"),
        optional_number("front_read_within_deg", 15.0, 0.1, 90.0,
                        "front_camera task: read codes only for an omni candidate this close to the heading (SanBot "
                        "sec. 4.4: 15)"),
        optional_number("front_read_column_deg", 8.0, 0.5, 90.0,
                        "front_camera task: read in the column this far either side of the candidate's bearing"),
        ParamSpec{"floor_rules", ParamType::boolean, false, ParamValue(true), std::nullopt, std::nullopt, 0, {},
                  "the Ball Blaster report's grass-above-goal and goal-below-grass rules (off on fields with poles)"},
    };
    for (const auto& name : field::color_names()) {
      k.push_back(ParamSpec{hsi_key(name), ParamType::number_array, false, std::nullopt, 0.0, 360.0, 0, {},
                            "an H,S box for " + name + ": [h_min_deg, h_max_deg, s_min, s_max] and optionally "
                            "[..., i_min, i_max] (HSI, s and i in 0..1)"});
    }
    return k;
  }();
  return keys;
}

void check_vision(const Board& board, Diagnostics& d) {
  const ParamSet& v = board.vision;
  const auto pos = [&](const std::string& key) { return v.has(key) ? v.position(key) : SourcePosition{}; };
  const auto* camera = board.device("head_camera");
  if (camera == nullptr) return;  // the task check has said so
  if (camera->role_params.string("pixel_format") != "yuyv") {
    d.error(board.file, camera->role_params.position("pixel_format"),
            "the camera task's vision reads YUYV frames; head_camera asks for '" +
                camera->role_params.string("pixel_format") + "'",
            "set pixel_format = \"yuyv\"");
  }

  if (camera->role_params.boolean("on_head") && board.device("pan_tilt") != nullptr && board.task("head") == nullptr) {
    d.error(board.file, camera->role_params.position("on_head"),
            "the head camera's bearings need the head's angles at each frame, but [executive.tasks] has no 'head' task",
            "add head = { divisor = 4 } (it reads the pan/tilt head), or set on_head = false for a fixed camera");
  }

  const auto boxes = hsi_colours(v);
  const std::string& table = v.string("table");
  if (table.empty() && boxes.empty()) {
    d.error(board.file, {}, "the camera task needs a colour table: [vision] has neither table nor <colour>_hsi boxes",
            "train one with `touchline vision train` and give table = \"<file>.lut\", or give boxes such as "
            "orange_hsi = [10, 35, 0.6, 1.0]");
  } else if (!table.empty() && !boxes.empty()) {
    d.error(board.file, pos("table"), "[vision] gives both a table file and " + hsi_key(boxes.front()) +
                                          ": one colour table, from one source",
            "remove the table or the _hsi boxes");
  }
  if (!table.empty() && boxes.empty()) {
    try {
      (void)vision::ColourTable::load(beside_board(board, table));
    } catch (const std::exception& e) {
      d.error(board.file, pos("table"), std::string("the colour table does not load: ") + e.what());
    }
  }
  for (const auto& name : boxes) {
    const auto& b = v.numbers(hsi_key(name));
    const bool sizes = b.size() == 4 || b.size() == 6;
    bool ranges = sizes && b[0] <= b[1] && b[2] <= b[3] && b[2] >= 0.0 && b[3] <= 1.0;
    if (ranges && b.size() == 6) ranges = b[4] <= b[5] && b[4] >= 0.0 && b[5] <= 1.0;
    if (!ranges) {
      d.error(board.file, pos(hsi_key(name)),
              hsi_key(name) + ": expected [h_min_deg, h_max_deg, s_min, s_max] or [..., i_min, i_max], hue in "
              "0..360 and s, i in 0..1, each minimum at most its maximum; found " + to_toml(b),
              "white_hsi = [0, 360, 0.0, 0.12, 0.8, 1.0] is white (any hue, little saturation, bright)");
    }
  }

  try {
    const auto k = vision_camera(board, "head_camera");
    const auto w = camera->role_params.integer("width"), h = camera->role_params.integer("height");
    if (k.width != w || k.height != h) {
      d.error(board.file, camera->role_params.position("calibration"),
              "the calibration is for " + std::to_string(k.width) + " x " + std::to_string(k.height) +
                  " frames, the camera gives " + std::to_string(w) + " x " + std::to_string(h),
              "calibrate at the size the board asks for");
    }
  } catch (const BoardError& e) {
    for (const auto& item : e.diagnostics()) d.error(item.file, item.position, item.message, item.hint);
  }

  if (!v.string("grass_colour").empty() && !vision::colour_class_named(v.string("grass_colour"))) {
    d.error(board.file, pos("grass_colour"), "grass_colour: '" + v.string("grass_colour") + "' is not a field colour");
  }
  const auto& f = board.field.model;
  const auto want = features(board);
  if (wants(want, "goals")) {
    if (f.goals.empty()) d.error(board.file, pos("features"), "features has 'goals' but the field has none");
    if (f.goals.size() > vision::Percepts::kMaxGoals) {
      d.error(board.file, pos("features"), "the field has " + std::to_string(f.goals.size()) + " goals; vision follows at most " +
                                               std::to_string(vision::Percepts::kMaxGoals));
    }
    for (const auto& g : f.goals) {
      if (!class_of(g.color)) d.error(board.file, pos("features"), "goal '" + g.name + "' is not painted a named colour");
    }
  }
  if (wants(want, "poles")) {
    if (f.poles.empty()) d.error(board.file, pos("features"), "features has 'poles' but the field has none");
    if (f.poles.size() > vision::Percepts::kMaxPoles) {
      d.error(board.file, pos("features"), "the field has " + std::to_string(f.poles.size()) + " poles; vision follows at most " +
                                               std::to_string(vision::Percepts::kMaxPoles));
    }
    for (const auto& p : f.poles) {
      try {
        (void)vision::PoleDetector::segment_classes(p);
      } catch (const std::invalid_argument& e) {
        d.error(board.file, pos("features"), e.what());
      }
    }
  }
  if (wants(want, "beacons") && f.beacons.empty()) {
    d.error(board.file, pos("features"), "features has 'beacons' but the field has none");
  }
}

vision::ColourTable vision_table(const Board& board) {
  const ParamSet& v = board.vision;
  const std::string& table = v.string("table");
  if (!table.empty()) {
    try {
      return vision::ColourTable::load(beside_board(board, table));
    } catch (const std::exception& e) {
      fail(board, "table", std::string("the colour table does not load: ") + e.what());
    }
  }
  std::vector<vision::HsBox> boxes;
  for (const auto& name : hsi_colours(v)) {
    const auto& b = v.numbers(hsi_key(name));
    vision::HsBox box{*vision::colour_class_named(name), b[0], b[1], b[2], b[3]};
    if (b.size() == 6) {
      box.i_min = b[4];
      box.i_max = b[5];
    }
    boxes.push_back(box);
  }
  return vision::ColourTable::from_hs_boxes(boxes);
}

hal::CameraIntrinsics vision_camera(const Board& board, const std::string& role) {
  const auto* camera = board.device(role);
  if (camera == nullptr) throw std::logic_error("vision_camera: no role " + role);
  const auto& p = camera->role_params;
  const std::string& file = p.string("calibration");
  if (file.empty()) {
    return hal::CameraIntrinsics::from_fov(static_cast<int>(p.integer("width")), static_cast<int>(p.integer("height")),
                                           hal::deg_to_rad(p.number("hfov_deg")));
  }
  try {
    return vision::read_camera_toml(beside_board(board, file));
  } catch (const std::exception& e) {
    Diagnostics d;
    d.error(board.file, p.position("calibration"), std::string("the camera calibration does not load: ") + e.what(),
            "write one with `touchline calibrate camera`");
    d.throw_if_any();
    throw;
  }
}

vision::FramePipelineConfig vision_pipeline_config(const Board& board, const std::string& role) {
  const ParamSet& v = board.vision;
  const auto& p = board.device(role)->role_params;
  const auto& f = board.field.model;
  vision::FramePipelineConfig c;
  c.camera = vision_camera(board, role);
  c.camera_height_m = p.number("mount_height_m");
  c.camera_forward_m = p.number("mount_forward_m");
  c.on_head = p.boolean("on_head") && board.device("pan_tilt") != nullptr;
  c.fixed_tilt_rad = hal::deg_to_rad(p.number("tilt_deg"));
  c.sampling_step = static_cast<int>(v.integer("sampling_step"));
  c.filter_min_same = static_cast<int>(v.integer("filter_min_same"));
  c.grass = *vision::colour_class_named(grass_colour(board));
  c.wall = *vision::colour_class_named(v.string("wall_colour"));
  const auto want = features(board);
  if (wants(want, "ball")) c.ball = *vision::colour_class_named(v.string("ball_colour"));
  c.ball_radius_m = v.number("ball_radius_m");
  c.ball_min_pixels = static_cast<int>(v.integer("ball_min_pixels"));
  c.goal_min_pixels = static_cast<int>(v.integer("goal_min_pixels"));
  if (wants(want, "goals")) {
    for (std::size_t i = 0; i < f.goals.size(); ++i) c.goals.push_back({i, *class_of(f.goals[i].color)});
  }
  if (wants(want, "poles")) {
    for (std::size_t i = 0; i < f.poles.size(); ++i) {
      c.poles.push_back({i, vision::PoleDetector::segment_classes(f.poles[i])});
    }
  }
  c.floor_rules = v.boolean("floor_rules") && c.poles.empty();
  c.beacons = wants(want, "beacons");
  c.beacon.threshold = static_cast<int>(v.integer("beacon_threshold"));
  return c;
}

}  // namespace touchline::boards
