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
  if (board.device("sonar") != nullptr) c.sonar_forward_m = board.world.number("body_radius_m");  // its mount
  c.planner = s.string("planner") == "potential_field" ? behaviour::BallBlasterConfig::Planner::potential_field
                                                      : behaviour::BallBlasterConfig::Planner::straight;
  c.field.body_radius_m = board.world.number("body_radius_m");
  c.field.repulsion = s.number("field_repulsion");
  c.field.influence_m = s.number("field_influence_m");
  c.field.vortex = s.number("field_vortex");
  c.state_timeout_s = s.number("state_timeout_s");
  return c;
}

}  // namespace touchline::boards
