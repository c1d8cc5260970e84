#pragma once
// A route for the path follower: waypoints in the field frame, some of them stops. At a
// stop the robot comes to rest on the waypoint, turns in place to its heading when it has
// one, and stands still for its stop time (the papers' stop-and-locate runs: SAURO's
// Table 1, SanBot's Fig. 11). A looped route closes from its last waypoint back to its
// first; an open one is driven once, and the robot stops and holds on its last waypoint.

#include <optional>
#include <string>
#include <vector>

namespace touchline::control {

struct Waypoint {
  double x_m = 0.0;
  double y_m = 0.0;
  std::optional<double> heading_rad;  // turn to this on arrival (makes the waypoint a stop)
  double stop_s = 0.0;                // stand still this long on arrival (> 0 makes it a stop)

  // The robot comes to rest here: it has a stop time or a heading to turn to.
  bool is_stop() const { return stop_s > 0.0 || heading_rad.has_value(); }
};

struct Route {
  std::vector<Waypoint> waypoints;
  bool loop = true;     // closes on itself and is driven again and again; false: once
  std::string source;   // where it came from, for the summary ("[motion] path", a file)
};

}  // namespace touchline::control
