// Route files (boards/route_file.hpp): values, comments, the optional header, and each
// fault with its line, column and message; and the board keys that name one.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "temp_board.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/route_file.hpp"
#include "touchline/hal/geometry.hpp"

namespace boards = touchline::boards;
using ::testing::HasSubstr;
using touchline::testing::replaced;
using touchline::testing::sim_board_text;
using touchline::testing::TempBoardDir;

namespace {
// The default board's field: 1.83 m x 1.22 m (ballblaster.toml).
boards::FieldSpec field() { return boards::load_board(touchline::testing::source_dir() / "boards" / "sim.toml").field; }

// The faults of a route file with `text`, one formatted diagnostic a line.
std::vector<std::string> faults(const std::string& text) {
  TempBoardDir dir;
  const auto path = dir.write("route.csv", text);
  boards::Diagnostics d;
  (void)boards::read_route_file(path, field(), d);
  std::vector<std::string> out;
  for (const auto& item : d.items()) out.push_back(item.format().substr(path.string().size()));
  return out;
}
}  // namespace

TEST(RouteFile, ReadsValuesCommentsAndAHeader) {
  TempBoardDir dir;
  const auto path = dir.write("route.csv",
                              "# a route\n"
                              "x, y, heading_deg, stop_s\n"
                              "\n"
                              "-0.5, -0.3          # through\n"
                              "0.4,-0.3, 90, 2.5   # a stop, turned to +y\n"
                              " 0.4 , 0.3 , , 1\n"
                              "0.0, 0.3, -180\n");
  const auto route = boards::load_route_file(path, field());
  ASSERT_EQ(route.waypoints.size(), 4u);
  EXPECT_EQ(route.source, path.string());
  const auto& w = route.waypoints;
  EXPECT_DOUBLE_EQ(w[0].x_m, -0.5);
  EXPECT_DOUBLE_EQ(w[0].y_m, -0.3);
  EXPECT_FALSE(w[0].heading_rad.has_value());
  EXPECT_EQ(w[0].stop_s, 0.0);
  EXPECT_FALSE(w[0].is_stop());
  EXPECT_NEAR(*w[1].heading_rad, M_PI / 2, 1e-12);
  EXPECT_DOUBLE_EQ(w[1].stop_s, 2.5);
  EXPECT_DOUBLE_EQ(w[2].x_m, 0.4);
  EXPECT_FALSE(w[2].heading_rad.has_value());  // an empty cell: no heading, but a stop time
  EXPECT_DOUBLE_EQ(w[2].stop_s, 1.0);
  EXPECT_TRUE(w[2].is_stop());
  EXPECT_NEAR(std::abs(*w[3].heading_rad), M_PI, 1e-12);  // a heading alone makes a stop too
  EXPECT_TRUE(w[3].is_stop());
}

TEST(RouteFile, AHeaderIsOptionalAndMayNameTheFirstColumnsOnly) {
  EXPECT_THAT(faults("0, 0\n0.5, 0\n"), ::testing::IsEmpty());
  EXPECT_THAT(faults("x, y\n0, 0\n0.5, 0\n"), ::testing::IsEmpty());
  EXPECT_THAT(faults("x, y, heading\n0, 0\n0.5, 0\n"),
              ::testing::ElementsAre(":1:1: error: expected a header 'x, y, heading_deg, stop_s' (or its first "
                                     "columns) or a waypoint, found 'x, y, heading'"));
}

TEST(RouteFile, EachFaultHasItsLineColumnAndWhatWasFound) {
  const auto f = faults("x, y, heading_deg, stop_s\n"
                        "0.0, 0.0\n"
                        "0.5, abc\n"            // line 3: a non-number, in column 6
                        "5.0, 0.0\n"            // line 4: outside the field
                        "0.2, 0.2, 0, -1\n"     // line 5: a negative stop time
                        "0.1, 0.1, 0, 1, 9\n"   // line 6: too many fields
                        "0.1\n"                 // line 7: too few
                        "0.3, 0.1, north\n");   // line 8: a heading that is not a number
  ASSERT_EQ(f.size(), 6u);
  EXPECT_EQ(f[0], ":3:6: error: field 2 (y): expected a number of metres, found 'abc'");
  EXPECT_EQ(f[1], ":4:1: error: waypoint (5.0, 0.0) is outside the field 'ballblaster' (1.83 m x 1.22 m, centred on the origin)");
  EXPECT_EQ(f[2], ":5:14: error: field 4 (stop_s): expected a stop time of 0 s or more, found '-1'");
  EXPECT_EQ(f[3], ":6:1: error: expected 2 to 4 fields (x, y, heading_deg, stop_s), found 5");
  EXPECT_EQ(f[4], ":7:1: error: expected 2 to 4 fields (x, y, heading_deg, stop_s), found 1");
  EXPECT_EQ(f[5], ":8:11: error: field 3 (heading_deg): expected a number of degrees, found 'north'");
}

TEST(RouteFile, ARouteNeedsTwoWaypointsAndALength) {
  EXPECT_THAT(faults("# nothing\n0.1, 0.2\n"),
              ::testing::ElementsAre(":2:1: error: expected at least two waypoints, found 1"));
  EXPECT_THAT(faults("# nothing at all\n"), ::testing::ElementsAre(": error: expected at least two waypoints, found 0"));
  EXPECT_THAT(faults("0.1, 0.2\n0.1, 0.2, 0, 1\n"),
              ::testing::ElementsAre(": error: the route has no length: all its waypoints are the same point"));
}

TEST(RouteFile, AMissingFileIsAClearError) {
  boards::Diagnostics d;
  (void)boards::read_route_file("/nonexistent/route.csv", field(), d);
  ASSERT_EQ(d.items().size(), 1u);
  EXPECT_EQ(d.items()[0].format(), "/nonexistent/route.csv: error: cannot read the route file: no such file");
  EXPECT_THROW(boards::load_route_file("/nonexistent/route.csv", field()), boards::BoardError);
}

TEST(RouteFile, ABoardNamesItsRouteFileBesideItAndSaysWhetherItLoops) {
  TempBoardDir dir;
  std::filesystem::create_directories(dir.path() / "paths");
  dir.write("paths/r.csv", "-0.5, -0.3\n0.4, -0.3, 90, 2\n");
  const std::string path_line = "path = [[-0.6, -0.35], [0.6, -0.35], [0.6, 0.35], [-0.6, 0.35]]";
  ASSERT_THAT(sim_board_text(), HasSubstr(path_line));
  const auto board = boards::load_board(
      dir.write("b.toml", replaced(sim_board_text(), path_line, "path_file = \"paths/r.csv\"\nloop = false")));
  ASSERT_EQ(board.route.waypoints.size(), 2u);
  EXPECT_FALSE(board.route.loop);
  EXPECT_DOUBLE_EQ(board.route.waypoints[1].stop_s, 2.0);
  EXPECT_EQ(board.route.source, (dir.path() / "paths" / "r.csv").string());

  // An inline path loops unless told otherwise, as it always did.
  const auto plain = boards::load_board(dir.write("plain.toml", sim_board_text()));
  EXPECT_TRUE(plain.route.loop);
  EXPECT_EQ(plain.route.waypoints.size(), 4u);
  EXPECT_EQ(plain.route.source, "[motion] path");

  // The file's faults come with the board's.
  dir.write("paths/bad.csv", "0, 0\n0.5, x\n");
  try {
    (void)boards::load_board(dir.write("bad.toml", replaced(sim_board_text(), path_line, "path_file = \"paths/bad.csv\"")));
    FAIL() << "a bad route file loaded";
  } catch (const boards::BoardError& e) {
    EXPECT_THAT(e.what(), HasSubstr("bad.csv:2:6: error: field 2 (y): expected a number of metres, found 'x'"));
  }
  // One route, not two, and not none.
  EXPECT_THROW(boards::load_board(dir.write("both.toml", replaced(sim_board_text(), path_line,
                                                                  path_line + "\npath_file = \"paths/r.csv\""))),
               boards::BoardError);
  EXPECT_THROW(boards::load_board(dir.write("none.toml", replaced(sim_board_text(), path_line, ""))),
               boards::BoardError);
}
