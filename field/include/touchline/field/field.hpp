#pragma once
// The field model: what a robot's environment contains, as plain data. One model is
// shared by the simulated world (which renders and senses it) and by localization (which
// matches observations against it). Loaded from the field files under boards/fields/.
//
// Field frame: origin at the centre of the field, x along its length, y to the left, z up,
// metres; headings counter-clockwise from +x.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace touchline::field {

using Point2 = std::array<double, 2>;
using Point3 = std::array<double, 3>;

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb&, const Rgb&) = default;
};

// The colours a field file may name, and their sRGB values as a camera under even light
// would see them.
std::optional<Rgb> named_color(std::string_view name);
const std::vector<std::string>& color_names();

struct LineSegment {  // a painted line on the carpet
  Point2 from{};
  Point2 to{};
  double width_m = 0.05;
};

struct CircleLine {  // a painted circle (the centre circle)
  Point2 center{};
  double radius_m = 0.0;
  double width_m = 0.05;
};

struct Goal {
  std::string name;
  Rgb color;
  Point2 center{};          // middle of the goal line
  double facing_rad = 0.0;  // the direction from the goal into the field
  double width_m = 0.0;     // between the posts
  double depth_m = 0.0;
  double height_m = 0.0;    // of the crossbar
};

struct Pole {  // a landmark pole of stacked coloured segments (RoboCup kid-size)
  std::string id;
  Point2 position{};
  double radius_m = 0.1;
  double segment_height_m = 0.2;
  std::vector<Rgb> segments;            // bottom to top
  std::vector<std::string> segment_names;
  double height_m() const { return segment_height_m * static_cast<double>(segments.size()); }
};

struct Beacon {  // a small light source (the SAURO room's infrared LEDs)
  std::string id;
  Point3 position{};
  double radius_m = 0.02;
  Rgb color{255, 255, 255};
  // How bright it glows: a pixel wholly covered by it would read `color` times this at the
  // camera's reference exposure (a white wall in the room's light reads about its colour,
  // 225). 0: no light of its own, a lit sphere like the ball. An LED is a small source far
  // brighter than a lit wall; a camera draws it through its lens's blur and saturates.
  double radiance = 0.0;
};

struct CodedLandmark {  // a QR code on a wall that carries its own pose (SanBot)
  std::string id;
  std::string payload;
  Point3 center{};
  double facing_rad = 0.0;  // the direction the printed side faces
  double size_m = 0.2;      // side of the square
};

struct Corner {  // a line junction used as a feature (ERSOW's L-shaped corners)
  std::string id;
  Point2 position{};
  std::string kind = "L";   // L, T or X
  std::vector<double> arms_rad;  // directions of its lines from the junction
};

struct Wall {
  Point2 from{};
  Point2 to{};
  double height_m = 0.5;
  Rgb color{230, 230, 230};
};

struct Grid {  // the accuracy measure of the AVBSLS paper: blocks over the whole area
  double block_m = 0.3;
  int columns = 0;
  int rows = 0;
};

struct Field {
  std::string name;
  std::string source;
  double length_m = 0.0;   // between the outer lines (or the walls)
  double width_m = 0.0;
  double border_m = 0.0;   // carpet beyond the lines, up to the area's edge
  Rgb carpet{30, 140, 50};  // the named colour "green"
  std::vector<LineSegment> lines;
  std::vector<CircleLine> circles;
  std::vector<Goal> goals;
  std::vector<Pole> poles;
  std::vector<Beacon> beacons;
  std::vector<CodedLandmark> coded_landmarks;
  std::vector<Corner> corners;
  std::vector<Wall> walls;   // inner or outer walls; the area's edge is a wall when `walled`
  bool walled = false;       // the area is closed by walls at its edge (robots stop there)
  double wall_height_m = 0.0;
  std::optional<Grid> grid;

  // The rectangle a robot can be in: the field and its border.
  double area_length_m() const { return length_m + 2.0 * border_m; }
  double area_width_m() const { return width_m + 2.0 * border_m; }
};

// Where a goal's posts stand on its goal line, as a robot in the field sees them: the
// left one and the right one (the goal's corner features of Ball Blaster 4.5, where the
// post meets the wall and the floor).
struct GoalMouth {
  Point2 left{};
  Point2 right{};
};
GoalMouth goal_mouth(const Goal& goal);

// The 30 cm block of the AVBSLS grid that holds (x, y), as (column, row) from the
// area's corner at (-x, -y); nullopt outside the grid.
std::optional<std::array<int, 2>> grid_block(const Field& field, double x_m, double y_m);

}  // namespace touchline::field
