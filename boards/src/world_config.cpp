#include "touchline/boards/world_config.hpp"

#include <algorithm>

#include "touchline/boards/drive_geometry.hpp"
#include "touchline/hal/geometry.hpp"

namespace touchline::boards {

bool board_simulates_any(const Board& board) {
  return std::any_of(board.devices.begin(), board.devices.end(), [](const auto& d) { return d.second.backend == "sim"; });
}

mocks::SimWorldConfig world_config(const Board& board, std::uint64_t seed, hal::Timestamp start) {
  const auto& w = board.world;
  const auto* drive = board.device("drive");
  mocks::SimWorldConfig c;
  const auto& model = board.field.model;
  c.field.length_m = board.field.length_m;
  c.field.width_m = board.field.width_m;
  c.field.walled = model.walled;
  for (const auto& wall : model.walls) c.field.walls.push_back({wall.from, wall.to});
  const auto& at = w.numbers("start");
  c.robot.start = {at[0], at[1], hal::wrap_angle(hal::deg_to_rad(at[2]))};
  c.robot.wheels = drive_geometry(drive->role_params);
  c.robot.body_radius_m = w.number("body_radius_m");
  c.robot.motor_time_constant_s = w.number("motor_time_constant_s");
  c.robot.motor_free_speed_rad_s = w.number("motor_free_speed_rad_s");
  c.robot.motor_deadband = w.number("motor_deadband");
  c.robot.slip_k_m = w.number("slip_k_m");
  c.robot.slip_std = w.number("slip_std");
  c.robot.radius_error_std = w.number("radius_error_std");
  c.ball.start_m = {w.numbers("ball")[0], w.numbers("ball")[1]};
  c.ball.radius_m = w.number("ball_radius_m");
  c.ball.rolling_decel_m_s2 = w.number("ball_rolling_decel_m_s2");
  c.ball.roller_max_turn_rad_s = hal::deg_to_rad(w.number("roller_max_turn_deg_s"));
  for (const auto& g : model.goals) c.goals.push_back({g.center, g.facing_rad, g.width_m, g.depth_m});
  for (const auto& o : w.points("other_robots")) {
    c.other_robots.push_back({{o[0], o[1]}, w.number("other_robot_radius_m"), w.number("other_robot_height_m")});
  }
  if (const auto& code = w.string("foreign_code"); !code.empty()) {
    const auto& held = w.numbers("foreign_code_at");
    c.foreign_codes.push_back({"foreign", code, {held[0], held[1], w.number("foreign_code_height_m")},
                               hal::wrap_angle(hal::deg_to_rad(held[2])), w.number("foreign_code_size_m")});
  }
  c.kidnap.at_s = w.number("kidnap_at_s");
  const auto& to = w.numbers("kidnap_to");
  c.kidnap.to = {to[0], to[1], hal::wrap_angle(hal::deg_to_rad(to[2]))};
  if (const auto* head = board.device("pan_tilt")) {
    c.head.max_speed_rad_s = hal::deg_to_rad(head->role_params.number("max_speed_deg_s"));
  }
  c.seed = seed;
  c.start = start;
  return c;
}

}  // namespace touchline::boards
