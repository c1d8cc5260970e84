#include "touchline/boards/route_file.hpp"

#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "touchline/hal/geometry.hpp"
#include "touchline/vision/csv_numbers.hpp"

namespace touchline::boards {

namespace {

constexpr std::array<const char*, 4> kColumns = {"x", "y", "heading_deg", "stop_s"};
constexpr const char* kColumnsText = "x, y, heading_deg, stop_s";

// A header line: no cell of it is a number.
bool is_header(const vision::CsvLine& line) {
  for (const auto& cell : line.cells) {
    if (vision::csv_number(cell.text)) return false;
  }
  return true;
}

std::string field_size(const FieldSpec& f) {
  std::ostringstream out;
  out << f.length_m << " m x " << f.width_m << " m, centred on the origin";
  return out.str();
}

}  // namespace

control::Route read_route_file(const std::filesystem::path& path, const FieldSpec& field, Diagnostics& diags) {
  const std::string file = path.string();
  control::Route route;
  route.source = file;
  if (!std::filesystem::is_regular_file(path)) {
    diags.error(file, {}, "cannot read the route file: " +
                              std::string(std::filesystem::exists(path) ? "it is not a regular file" : "no such file"));
    return route;
  }
  std::vector<vision::CsvLine> lines;
  try {
    lines = vision::read_csv_lines(path);
  } catch (const std::runtime_error& e) {
    diags.error(file, {}, std::string("cannot read the route file: ") + e.what());
    return route;
  }
  const std::size_t errors_before = diags.items().size();
  std::size_t first = 0;
  if (!lines.empty() && is_header(lines.front())) {
    const auto& h = lines.front();
    bool ok = h.cells.size() >= 2 && h.cells.size() <= kColumns.size();
    for (std::size_t i = 0; ok && i < h.cells.size(); ++i) ok = h.cells[i].text == kColumns[i];
    if (!ok) {
      diags.error(file, {h.line, 1}, "expected a header '" + std::string(kColumnsText) + "' (or its first columns) or a waypoint, found '" + h.text + "'");
    }
    first = 1;
  }
  const bool inside_known = field.length_m > 0.0 && field.width_m > 0.0;
  for (std::size_t r = first; r < lines.size(); ++r) {
    const auto& l = lines[r];
    if (l.cells.size() < 2 || l.cells.size() > kColumns.size()) {
      diags.error(file, {l.line, 1},
                  "expected 2 to 4 fields (" + std::string(kColumnsText) + "), found " + std::to_string(l.cells.size()));
      continue;
    }
    std::array<std::optional<double>, 4> v{};
    bool row_ok = true;
    for (std::size_t c = 0; c < l.cells.size(); ++c) {
      const auto& cell = l.cells[c];
      const bool may_be_empty = c >= 2;  // heading and stop time
      if (cell.text.empty() && may_be_empty) continue;
      v[c] = vision::csv_number(cell.text);
      if (!v[c]) {
        diags.error(file, {l.line, cell.column},
                    "field " + std::to_string(c + 1) + " (" + kColumns[c] + "): expected a number" +
                        (c == 3 ? " of seconds" : c == 2 ? " of degrees" : " of metres") + ", found '" + cell.text + "'");
        row_ok = false;
      }
    }
    if (v[3] && *v[3] < 0.0) {
      diags.error(file, {l.line, l.cells[3].column},
                  "field 4 (stop_s): expected a stop time of 0 s or more, found '" + l.cells[3].text + "'");
      row_ok = false;
    }
    if (v[0] && v[1] && inside_known && (std::abs(*v[0]) > field.length_m / 2 || std::abs(*v[1]) > field.width_m / 2)) {
      diags.error(file, {l.line, l.cells[0].column},
                  "waypoint (" + l.cells[0].text + ", " + l.cells[1].text + ") is outside the field '" + field.name +
                      "' (" + field_size(field) + ")");
      row_ok = false;
    }
    if (!row_ok) continue;
    control::Waypoint w;
    w.x_m = *v[0];
    w.y_m = *v[1];
    if (v[2]) w.heading_rad = hal::wrap_angle(hal::deg_to_rad(*v[2]));
    w.stop_s = v[3].value_or(0.0);
    route.waypoints.push_back(w);
  }
  if (diags.items().size() == errors_before) {
    if (route.waypoints.size() < 2) {
      const int last = lines.empty() ? 0 : lines.back().line;
      diags.error(file, {last, last > 0 ? 1 : 0},
                  "expected at least two waypoints, found " + std::to_string(route.waypoints.size()));
    } else {
      double length = 0.0;
      for (std::size_t i = 1; i < route.waypoints.size(); ++i) {
        length += std::hypot(route.waypoints[i].x_m - route.waypoints[i - 1].x_m,
                             route.waypoints[i].y_m - route.waypoints[i - 1].y_m);
      }
      if (!(length > 0.0)) diags.error(file, {}, "the route has no length: all its waypoints are the same point");
    }
  }
  return route;
}

control::Route load_route_file(const std::filesystem::path& file, const FieldSpec& field) {
  Diagnostics diags;
  control::Route route = read_route_file(file, field, diags);
  diags.throw_if_any();
  return route;
}

}  // namespace touchline::boards
