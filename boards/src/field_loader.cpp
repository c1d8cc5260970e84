#include "field_loader.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

#include "toml_schema.hpp"

namespace touchline::boards {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

ParamSpec point2(std::string key, std::string help, bool required = true) {
  return {std::move(key), ParamType::number_array, required, std::nullopt, -1000.0, 1000.0, 2, {}, std::move(help)};
}
ParamSpec point3(std::string key, std::string help) {
  return {std::move(key), ParamType::number_array, true, std::nullopt, -1000.0, 1000.0, 3, {}, std::move(help)};
}
ParamSpec color(std::string key, std::string fallback, std::string help) {
  return optional_string(std::move(key), std::move(fallback), std::move(help), field::color_names());
}

field::Rgb rgb(const ParamSet& p, const std::string& key) { return *field::named_color(p.string(key)); }
field::Point2 p2(const ParamSet& p, const std::string& key) { return {p.numbers(key)[0], p.numbers(key)[1]}; }
field::Point3 p3(const ParamSet& p, const std::string& key) {
  return {p.numbers(key)[0], p.numbers(key)[1], p.numbers(key)[2]};
}

class FieldLoader {
 public:
  FieldLoader(const std::filesystem::path& path, Diagnostics& d) : file_(path.string()), path_(path), diags_(d) {}

  void load(field::Field& f) {
    toml::table root;
    try {
      root = toml::parse_file(path_.string());
    } catch (const toml::parse_error& e) {
      diags_.error(file_, position_of(e.source()), "not valid TOML: " + std::string(e.description()));
      return;
    }
    check_known_keys(root, {"field", "lines", "circles", "goals", "poles", "beacons", "coded_landmarks", "corners",
                            "walls", "grid"},
                     file_, "the field file", diags_);
    const toml::table* t = subtable(root, "field", file_, "the field file", diags_);
    if (t == nullptr) {
      diags_.error(file_, {1, 1}, "the field file has no [field] table");
      return;
    }
    static const std::vector<ParamSpec> field_keys = {
        required_string("name", "the field's name"),
        optional_string("source", "", "where the dimensions come from"),
        required_number("length_m", 0.1, 100.0, "length between the outer lines (or walls) along x, metres"),
        required_number("width_m", 0.1, 100.0, "width along y, metres"),
        optional_number("border_m", 0.0, 0.0, 20.0, "carpet beyond the outer lines, metres"),
        color("carpet", "green", "the carpet's colour"),
        ParamSpec{"walled", ParamType::boolean, false, ParamValue(false), std::nullopt, std::nullopt, 0, {},
                  "walls close the area at its edge (robots stop there; sonar sees them)"},
        optional_number("wall_height_m", 0.1, 0.0, 5.0, "height of those walls"),
    };
    ParamSet p;
    const std::size_t before = diags_.items().size();
    validate_table(*t, field_keys, {}, file_, "[field]", diags_, p);
    if (diags_.items().size() != before) return;
    f.name = p.string("name");
    f.source = p.string("source");
    f.length_m = p.number("length_m");
    f.width_m = p.number("width_m");
    f.border_m = p.number("border_m");
    f.carpet = rgb(p, "carpet");
    f.walled = p.boolean("walled");
    f.wall_height_m = p.number("wall_height_m");

    each(root, "lines",
         {point2("from", "one end [x, y]"), point2("to", "the other end [x, y]"),
          optional_number("width_m", 0.05, 0.001, 1.0, "the painted width")},
         [&](const ParamSet& e) { f.lines.push_back({p2(e, "from"), p2(e, "to"), e.number("width_m")}); });
    each(root, "circles",
         {point2("center", "[x, y]"), required_number("radius_m", 0.01, 100.0, "to the line's middle"),
          optional_number("width_m", 0.05, 0.001, 1.0, "the painted width")},
         [&](const ParamSet& e) { f.circles.push_back({p2(e, "center"), e.number("radius_m"), e.number("width_m")}); });
    each(root, "goals",
         {required_string("name", "e.g. \"yellow\""), color("color", "white", "the goal's colour"),
          point2("center", "middle of the goal line [x, y]"),
          required_number("facing_deg", -360.0, 360.0, "direction from the goal into the field"),
          required_number("width_m", 0.05, 20.0, "between the posts"),
          optional_number("depth_m", 0.4, 0.0, 5.0, "how far the goal reaches back"),
          required_number("height_m", 0.05, 5.0, "of the crossbar")},
         [&](const ParamSet& e) {
           f.goals.push_back({e.string("name"), rgb(e, "color"), p2(e, "center"), e.number("facing_deg") * kDeg,
                              e.number("width_m"), e.number("depth_m"), e.number("height_m")});
         });
    each(root, "poles",
         {required_string("id", "a name for the pole"), point2("position", "[x, y]"),
          optional_number("radius_m", 0.1, 0.005, 2.0, "the pole's radius"),
          optional_number("segment_height_m", 0.2, 0.01, 5.0, "height of each coloured segment"),
          ParamSpec{"segments", ParamType::string_array, true, std::nullopt, std::nullopt, std::nullopt, 0, {},
                    "colours bottom to top, e.g. [\"yellow\", \"blue\", \"yellow\"]"}},
         [&](const ParamSet& e) {
           field::Pole pole{e.string("id"), p2(e, "position"), e.number("radius_m"), e.number("segment_height_m"), {}, {}};
           check_inside(f, pole.position, e.position("position"), "pole '" + pole.id + "'");
           for (const auto& name : e.strings("segments")) {
             if (auto c = field::named_color(name)) {
               pole.segments.push_back(*c);
               pole.segment_names.push_back(name);
             } else {
               diags_.error(file_, e.position("segments"), "unknown colour '" + name + "' in 'segments' of [[poles]]",
                            "colours: " + join(field::color_names()));
             }
           }
           f.poles.push_back(std::move(pole));
         });
    each(root, "beacons",
         {required_string("id", "a name for the beacon"), point3("position", "[x, y, z]"),
          optional_number("radius_m", 0.02, 0.001, 1.0, "radius of the glowing part"),
          color("color", "white", "as the camera sees it"),
          optional_number("radiance", 0.0, 0.0, 1e6,
                          "how bright it glows, in times its colour at the camera's reference exposure (0: no light "
                          "of its own)")},
         [&](const ParamSet& e) {
           f.beacons.push_back(
               {e.string("id"), p3(e, "position"), e.number("radius_m"), rgb(e, "color"), e.number("radiance")});
           check_inside(f, {f.beacons.back().position[0], f.beacons.back().position[1]}, e.position("position"),
                        "beacon '" + e.string("id") + "'");
         });
    each(root, "coded_landmarks",
         {required_string("id", "a name for the landmark"), required_string("payload", "the text the code carries"),
          point3("center", "[x, y, z] of the code's centre"),
          required_number("facing_deg", -360.0, 360.0, "the direction its printed side faces"),
          optional_number("size_m", 0.2, 0.01, 5.0, "side of the square")},
         [&](const ParamSet& e) {
           f.coded_landmarks.push_back({e.string("id"), e.string("payload"), p3(e, "center"),
                                        e.number("facing_deg") * kDeg, e.number("size_m")});
           check_inside(f, {f.coded_landmarks.back().center[0], f.coded_landmarks.back().center[1]},
                        e.position("center"), "coded landmark '" + e.string("id") + "'");
         });
    each(root, "corners",
         {required_string("id", "a name for the corner"), point2("position", "[x, y] of the junction"),
          optional_string("kind", "L", "the junction's shape", {"L", "T", "X"}),
          ParamSpec{"arms_deg", ParamType::number_array, true, std::nullopt, -360.0, 360.0, 0, {},
                    "directions of its lines from the junction, degrees"}},
         [&](const ParamSet& e) {
           field::Corner c{e.string("id"), p2(e, "position"), e.string("kind"), {}};
           check_inside(f, c.position, e.position("position"), "corner '" + c.id + "'");
           for (double a : e.numbers("arms_deg")) c.arms_rad.push_back(a * kDeg);
           f.corners.push_back(std::move(c));
         });
    each(root, "walls",
         {point2("from", "one end [x, y]"), point2("to", "the other end [x, y]"),
          optional_number("height_m", 0.5, 0.01, 10.0, "the wall's height"), color("color", "white", "its colour")},
         [&](const ParamSet& e) {
           f.walls.push_back({p2(e, "from"), p2(e, "to"), e.number("height_m"), rgb(e, "color")});
         });
    if (const toml::table* g = subtable(root, "grid", file_, "the field file", diags_)) {
      static const std::vector<ParamSpec> grid_keys = {
          required_number("block_m", 0.01, 10.0, "side of one block"),
          required_integer("columns", 1, 10000, "blocks along x"), required_integer("rows", 1, 10000, "blocks along y")};
      ParamSet gp;
      validate_table(*g, grid_keys, {}, file_, "[grid]", diags_, gp);
      if (gp.has("block_m") && gp.has("columns") && gp.has("rows")) {
        f.grid = field::Grid{gp.number("block_m"), static_cast<int>(gp.integer("columns")),
                             static_cast<int>(gp.integer("rows"))};
      }
    }
  }

 private:
  static std::string join(const std::vector<std::string>& v) {
    std::string out;
    for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
    return out;
  }

  // Validates each table of the array `key` and hands the good ones to `use`.
  template <class Use>
  void each(const toml::table& root, const char* key, const std::vector<ParamSpec>& specs, Use use) {
    const toml::node* node = root.get(key);
    if (node == nullptr) return;
    const toml::array* arr = node->as_array();
    const std::string where = std::string("[[") + key + "]]";
    if (arr == nullptr) {
      diags_.error(file_, position_of(node->source()),
                   "'" + std::string(key) + "' must be an array of tables (" + where + "), found " + describe(node->type()));
      return;
    }
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const toml::table* t = (*arr)[i].as_table();
      const std::string item = where + " number " + std::to_string(i + 1);
      if (t == nullptr) {
        diags_.error(file_, position_of((*arr)[i].source()), item + " must be a table, found " + describe((*arr)[i].type()));
        continue;
      }
      const std::size_t before = diags_.items().size();
      ParamSet p;
      validate_table(*t, specs, {}, file_, item, diags_, p);
      if (diags_.items().size() == before) use(p);
    }
  }

  void check_inside(const field::Field& f, field::Point2 at, SourcePosition where, const std::string& what) {
    if (std::abs(at[0]) <= f.area_length_m() / 2.0 + 1e-9 && std::abs(at[1]) <= f.area_width_m() / 2.0 + 1e-9) return;
    char size[96];
    std::snprintf(size, sizeof size, "%.2f m x %.2f m", f.area_length_m(), f.area_width_m());
    diags_.error(file_, where, what + " lies outside the field's area (" + size + " with the border, centred on the origin)");
  }

  std::string file_;
  std::filesystem::path path_;
  Diagnostics& diags_;
};

}  // namespace

void load_field_file(const std::filesystem::path& path, Diagnostics& diagnostics, field::Field& out) {
  FieldLoader(path, diagnostics).load(out);
}

}  // namespace touchline::boards
