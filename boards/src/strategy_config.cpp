#include "touchline/boards/strategy_config.hpp"

#include <algorithm>
#include <cmath>

#include "touchline/hal/geometry.hpp"

namespace touchline::boards {

const std::vector<ParamSpec>& strategy_keys() {
  static const std::vector<ParamSpec> keys = {
      optional_string("kind", "ballblaster",
                      "the behaviour: ballblaster (the Ball Blaster report's state machine, section 3.1)",
                      {"ballblaster"}),
      required_string("attack_goal", "the name of the field's goal to score in"),
      optional_number("cruise_speed_m_s", 0.3, 0.01, 5.0, "driving speed to the ball and to the goal"),
      optional_number("approach_speed_m_s", 0.12, 0.01, 2.0, "ADJUST TO BALL: the creep into the roller"),
      optional_number("turn_rate_deg_s", 140.0, 1.0, 2000.0, "turning on the spot without the ball"),
      optional_number("carry_turn_rate_deg_s", 70.0, 1.0, 2000.0,
                      "turning with the ball: below what the roller holds ([world] roller_max_turn_deg_s)"),
      optional_number("adjust_distance_m", 0.35, 0.05, 5.0, "GO TO BALL hands over to ADJUST TO BALL this close"),
      optional_number("adjust_tolerance_deg", 5.0, 0.5, 45.0, "ADJUST TO BALL: facing the ball within this"),
      optional_number("look_hold_s", 0.25, 0.0, 5.0, "FIND BALL: the head holds still this long at each angle"),
      optional_number("search_tilt_deg", -15.0, -90.0, 45.0, "FIND BALL: the head's tilt"),
      optional_number("ball_lost_after_s", 2.5, 0.1, 60.0, "a ball not seen for longer is looked for again"),
      optional_number("obstacle_m", 0.15, 0.0, 5.0, "the sonar's distance that stops the robot and turns it away"),
      optional_number("state_timeout_s", 12.0, 1.0, 3600.0, "a state (but FIND BALL) that lasts longer starts over"),
      optional_string("planner", "straight",
                      "GO TO BALL and SCORE: straight at the target with the sonar's stop-and-turn (the report's simple "
                      "strategy), or down a potential field of the walls and the sonar's echoes (its advanced one)",
                      {"straight", "potential_field"}),
      optional_number("field_repulsion", 0.004, 0.0, 10.0, "potential_field: k_r, the walls' and echoes' push"),
      optional_number("field_influence_m", 0.2, 0.01, 5.0, "potential_field: d0, how near an obstacle pushes"),
      optional_number("field_vortex", 1.0, 0.0, 10.0,
                      "potential_field: the tangential push round an obstacle, as a share of its repulsion"),
      optional_boolean("stall_recovery", true,
                       "a stall (the wheels drive on, the sonar's view does not come nearer) backs the robot off; "
                       "false: stalls are counted only"),
      optional_number("stall_travel_m", 0.1, 0.02, 1.0,
                      "the stall detector judges the wheels' last this much of travel ahead ..."),
      optional_number("stall_window_s", 1.0, 0.1, 1.2, "... if they drove it within this"),
      optional_number("back_off_m", 0.2, 0.0, 2.0, "after a stall: how far the robot backs off"),
      optional_number("detour_m", 0.25, 0.0, 2.0,
                      "straight planner, after backing off: how far it runs past, turned towards the target's side"),
  };
  return keys;
}

namespace {
const field::Goal* attack_goal(const Board& board) {
  if (!board.strategy.has("attack_goal")) return nullptr;
  const auto& name = board.strategy.string("attack_goal");
  const auto& goals = board.field.model.goals;
  const auto it = std::find_if(goals.begin(), goals.end(), [&](const field::Goal& g) { return g.name == name; });
  return it == goals.end() ? nullptr : &*it;
}
}  // namespace

namespace {
// The walls as the sonar meets them: each edge of the area broken by the goal mouths in
// it, each goal's recess (its sides and back), and the field's inner walls. An open
// field's edges are no walls (the sonar sees past them); false when they do not fit.
bool sonar_walls(const Board& board, behaviour::StallDetectorConfig& s) {
  const auto& f = board.field.model;
  const double hx = board.field.length_m / 2.0, hy = board.field.width_m / 2.0;
  std::vector<behaviour::WallSegment> walls;
  // The edges, each from one corner to the next, and the mouths along it (from, to).
  const std::array<std::array<std::array<double, 2>, 2>, 4> edges = {
      {{{{hx, -hy}, {hx, hy}}}, {{{-hx, -hy}, {-hx, hy}}}, {{{-hx, hy}, {hx, hy}}}, {{{-hx, -hy}, {hx, -hy}}}}};
  for (const auto& e : edges) {
    if (!f.walled) break;
    const double ex = e[1][0] - e[0][0], ey = e[1][1] - e[0][1], len = std::hypot(ex, ey);
    std::vector<std::array<double, 2>> gaps;  // along the edge, from its first corner
    for (const auto& g : f.goals) {
      const double ax = g.center[0] - e[0][0], ay = g.center[1] - e[0][1];
      if (std::abs(ax * ey - ay * ex) / len > 1e-6) continue;  // not on this edge
      const double along = (ax * ex + ay * ey) / len;
      gaps.push_back({along - g.width_m / 2.0, along + g.width_m / 2.0});
    }
    std::sort(gaps.begin(), gaps.end());
    double from = 0.0;
    const auto point = [&](double t) -> std::array<double, 2> { return {e[0][0] + ex * t / len, e[0][1] + ey * t / len}; };
    for (const auto& gap : gaps) {
      if (gap[0] > from) walls.push_back({point(from), point(gap[0])});
      from = std::max(from, gap[1]);
    }
    if (from < len) walls.push_back({point(from), point(len)});
  }
  for (const auto& g : f.goals) {
    const double c = std::cos(g.facing_rad), sn = std::sin(g.facing_rad), half = g.width_m / 2.0;
    const auto at = [&](double into, double across) -> std::array<double, 2> {
      return {g.center[0] + c * into - sn * across, g.center[1] + sn * into + c * across};
    };
    if (!(g.depth_m > 0.0)) continue;
    walls.push_back({at(0.0, half), at(-g.depth_m, half)});
    walls.push_back({at(-g.depth_m, half), at(-g.depth_m, -half)});
    walls.push_back({at(-g.depth_m, -half), at(0.0, -half)});
  }
  for (const auto& w : f.walls) walls.push_back({w.from, w.to});
  if (walls.size() > s.walls.size()) return false;
  std::copy(walls.begin(), walls.end(), s.walls.begin());
  s.wall_count = walls.size();
  return true;
}
}  // namespace

void check_strategy(const Board& board, Diagnostics& d) {
  const bool motion = board.task("motion") != nullptr;
  const bool strategy = board.task("strategy") != nullptr;
  if (motion && strategy) {
    d.error(board.file, board.task("strategy")->position,
            "tasks 'motion' and 'strategy' both drive the wheels; a board has one of them",
            "remove one: motion follows [motion] path, strategy plays by [strategy]");
  }
  if (!motion && !strategy) {
    d.error(board.file, {1, 1}, "[executive.tasks] has no task that drives: neither 'motion' nor 'strategy'",
            "add motion = { divisor = 4 } with a [motion] path, or strategy = { divisor = 4 } with [strategy]");
  }
  if (!strategy) return;
  if (board.strategy.has("attack_goal") && attack_goal(board) == nullptr) {
    std::string names;
    for (const auto& g : board.field.model.goals) names += (names.empty() ? "" : ", ") + g.name;
    d.error(board.file, board.strategy.position("attack_goal"),
            "attack_goal '" + board.strategy.string("attack_goal") + "' is not a goal of field '" + board.field.name + "'",
            names.empty() ? "the field has no goals" : "its goals: " + names);
  }
  if (board.task("sensors") == nullptr || board.device("ball_sensors") == nullptr) {
    d.error(board.file, board.task("strategy")->position,
            "the strategy knows it holds the ball from the ball sensors, but the board has no 'sensors' task with "
            "ball_sensors",
            "add [devices.ball_sensors] and sensors = { divisor = 2, offset = 1 }");
  }
  if (board.task("camera") == nullptr || board.task("head") == nullptr) {
    d.error(board.file, board.task("strategy")->position,
            "the strategy finds the ball with the head camera and points the head, but [executive.tasks] lacks "
            "'camera' or 'head'",
            "add camera and head tasks (see boards/sim.toml)");
  }
}

std::size_t attack_goal_index(const Board& board) {
  const auto* g = attack_goal(board);
  return g == nullptr ? 0 : static_cast<std::size_t>(g - board.field.model.goals.data());
}

behaviour::BallBlasterConfig ball_blaster_config(const Board& board) {
  const ParamSet& s = board.strategy;
  behaviour::BallBlasterConfig c;
  const field::Goal* goal = attack_goal(board);
  c.attack_goal = {goal->center[0], goal->center[1], goal->facing_rad};
  c.goal_depth_m = goal->depth_m;
  c.goal_width_m = goal->width_m;
  c.field_length_m = board.field.length_m;
  c.field_width_m = board.field.width_m;
  if (const auto* camera = board.device("head_camera")) {
    c.camera_height_m = camera->role_params.number("mount_height_m");
    c.camera_forward_m = camera->role_params.number("mount_forward_m");
  }
  if (const auto* head = board.device("pan_tilt")) {
    const auto& p = head->role_params;
    c.head_pan_limit_rad = hal::deg_to_rad(std::min(-p.number("pan_min_deg"), p.number("pan_max_deg")));
    c.head_tilt_min_rad = hal::deg_to_rad(p.number("tilt_min_deg"));
  }
  c.cruise_speed_m_s = s.number("cruise_speed_m_s");
  c.approach_speed_m_s = s.number("approach_speed_m_s");
  c.turn_rate_rad_s = hal::deg_to_rad(s.number("turn_rate_deg_s"));
  c.carry_turn_rate_rad_s = hal::deg_to_rad(s.number("carry_turn_rate_deg_s"));
  c.adjust_distance_m = s.number("adjust_distance_m");
  c.adjust_tolerance_rad = hal::deg_to_rad(s.number("adjust_tolerance_deg"));
  c.look_hold_s = s.number("look_hold_s");
  c.search_tilt_rad = hal::deg_to_rad(s.number("search_tilt_deg"));
  c.ball_lost_after_s = s.number("ball_lost_after_s");
  c.obstacle_m = s.number("obstacle_m");
  if (const auto* sonar = board.device("sonar")) {
    c.sonar_forward_m = board.world.number("body_radius_m");  // its mount
    c.stall.sonar_forward_m = c.sonar_forward_m;
    c.stall.sonar_half_fov_rad = hal::deg_to_rad(sonar->role_params.number("field_of_view_deg")) / 2.0;
  }
  c.planner = s.string("planner") == "potential_field" ? behaviour::BallBlasterConfig::Planner::potential_field
                                                      : behaviour::BallBlasterConfig::Planner::straight;
  c.field.body_radius_m = board.world.number("body_radius_m");
  c.field.repulsion = s.number("field_repulsion");
  c.field.influence_m = s.number("field_influence_m");
  c.field.vortex = s.number("field_vortex");
  c.state_timeout_s = s.number("state_timeout_s");
  c.stall_recovery = s.boolean("stall_recovery");
  c.stall.window_s = s.number("stall_window_s");
  c.stall.min_travel_m = s.number("stall_travel_m");
  // A field with more walls than the detector holds: only "too near" is judged.
  if (!sonar_walls(board, c.stall)) c.stall.wall_count = 0;
  c.back_off_m = s.number("back_off_m");
  c.detour_m = s.number("detour_m");
  return c;
}

}  // namespace touchline::boards
