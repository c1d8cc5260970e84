#include "touchline/mocks/sim_world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace touchline::mocks {

SimWorld::SimWorld(const SimWorldConfig& config)
    : config_(config), history_(kHistory), kinematics_(hal::WheelKinematics::checked(config.robot.wheels, "sim world")), rng_(config.seed) {
  const auto& r = config.robot;
  if (!(config.field.length_m > 0.0) || !(config.field.width_m > 0.0)) {
    throw std::invalid_argument("sim world: the field must have a positive length and width");
  }
  if (!(r.slip_k_m >= 0.0)) throw std::invalid_argument("sim world: the slip parameter k must be non-negative");
  if (!(r.motor_free_speed_rad_s > 0.0) || !(r.motor_deadband >= 0.0 && r.motor_deadband < 1.0)) {
    throw std::invalid_argument("sim world: the motor's free speed must be positive and its deadband in [0, 1)");
  }
  if (config.step <= hal::Duration::zero()) throw std::invalid_argument("sim world: the step must be positive");
  if (std::abs(r.start.x_m) > config.field.length_m / 2 || std::abs(r.start.y_m) > config.field.width_m / 2) {
    throw std::invalid_argument("sim world: the robot starts outside the field");
  }
  for (const auto& o : config.other_robots) {
    if (!(o.radius_m > 0.0) || !(o.height_m > 0.0)) {
      throw std::invalid_argument("sim world: another robot's radius and height must be positive");
    }
  }
  for (std::size_t i = 0; i < kinematics_.wheel_count(); ++i) radius_error_[i] = r.radius_error_std * unit_normal_(rng_);
  if (config.ball.radius_m <= 0.0 || config.head.max_speed_rad_s <= 0.0) {
    throw std::invalid_argument("sim world: the ball radius and the head's speed must be positive");
  }
  for (const auto& g : config.goals) {
    if (!(g.width_m > 2.0 * config.ball.radius_m) || !(g.depth_m >= 0.0)) {
      throw std::invalid_argument("sim world: a goal must be wider than the ball and of non-negative depth");
    }
  }
  goal_events_.reserve(kMaxGoalEvents);
  // Each goal's sides and back, as walls the sonar sees through the mouth.
  for (const auto& g : config.goals) {
    const double c = std::cos(g.facing_rad), s = std::sin(g.facing_rad);
    const auto at = [&](double into, double across) -> std::array<double, 2> {
      return {g.center[0] + c * into - s * across, g.center[1] + s * into + c * across};
    };
    const double half = g.width_m / 2.0;
    recess_walls_.push_back({at(0.0, half), at(-g.depth_m, half)});
    recess_walls_.push_back({at(-g.depth_m, half), at(-g.depth_m, -half)});
    recess_walls_.push_back({at(-g.depth_m, -half), at(0.0, -half)});
  }
  state_.time = config.start;
  last_held_at_ = config.start;
  state_.pose = config.robot.start;
  state_.ball_m = config.ball.start_m;
  head_speed_ = config.head.max_speed_rad_s;
  history_[0] = state_;
}

std::uint64_t SimWorld::device_seed(std::string_view device_name) const {
  // FNV-1a of the name, mixed with the world's seed (splitmix64 finaliser).
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (char c : device_name) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  std::uint64_t z = h ^ (config_.seed + 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

void SimWorld::set_start(hal::Timestamp t) {
  std::lock_guard lock(mutex_);
  if (step_index_ != 0) throw std::logic_error("sim world: set_start() after the world has stepped");
  config_.start = t;
  state_.time = t;
  history_[0] = state_;
}

void SimWorld::command_wheel_speeds(hal::Timestamp t, const hal::WheelSpeeds& speeds) {
  std::lock_guard lock(mutex_);
  advance_locked(t);
  command_ = speeds.rad_s;
  duty_driven_ = {};
}

void SimWorld::command_wheel_duty(hal::Timestamp t, std::size_t wheel, double duty) {
  if (wheel >= kinematics_.wheel_count()) throw std::out_of_range("SimWorld::command_wheel_duty: no such wheel");
  std::lock_guard lock(mutex_);
  advance_locked(t);
  duty_[wheel] = std::clamp(duty, -1.0, 1.0);
  duty_driven_[wheel] = true;
}

void SimWorld::command_wheel_speeds(hal::Timestamp t, double left_rad_s, double right_rad_s) {
  hal::WheelSpeeds speeds;
  speeds.rad_s[0] = left_rad_s;
  speeds.rad_s[1] = right_rad_s;
  command_wheel_speeds(t, speeds);
}

void SimWorld::command_head(hal::Timestamp t, double pan_rad, double tilt_rad, double speed_rad_s) {
  std::lock_guard lock(mutex_);
  advance_locked(t);
  head_goal_ = {pan_rad, tilt_rad};
  head_speed_ = speed_rad_s > 0.0 ? std::min(speed_rad_s, config_.head.max_speed_rad_s) : config_.head.max_speed_rad_s;
}

void SimWorld::command_roller(hal::Timestamp t, bool on) {
  std::lock_guard lock(mutex_);
  advance_locked(t);
  roller_on_ = on;
  if (!on) state_.ball_held = false;
}

std::vector<SimGoalEvent> SimWorld::goal_events() const {
  std::lock_guard lock(mutex_);
  return goal_events_;
}

std::uint64_t SimWorld::goals() const {
  std::lock_guard lock(mutex_);
  return goals_;
}

std::uint64_t SimWorld::kidnaps() const {
  std::lock_guard lock(mutex_);
  return kidnaps_;
}

void SimWorld::advance_to(hal::Timestamp t) {
  std::lock_guard lock(mutex_);
  advance_locked(t);
}

void SimWorld::advance_locked(hal::Timestamp t) {
  const double dt = hal::to_seconds(config_.step);
  while (state_.time + config_.step <= t) {
    step_once(dt);
    state_.time += config_.step;
    ++step_index_;
    history_[static_cast<std::size_t>(step_index_) % kHistory] = state_;
  }
}

SimWorldState SimWorld::state_at(hal::Timestamp t) {
  std::lock_guard lock(mutex_);
  if (t >= state_.time) {
    advance_locked(t);
    return state_;
  }
  // The grid step at or before t, counted from the start.
  const std::int64_t k = (t - config_.start).count() / config_.step.count();
  if (k < 0 || step_index_ - k >= static_cast<std::int64_t>(kHistory)) {
    ++history_misses_;
    const std::int64_t oldest = std::max<std::int64_t>(0, step_index_ - static_cast<std::int64_t>(kHistory) + 1);
    return history_[static_cast<std::size_t>(oldest) % kHistory];
  }
  return history_[static_cast<std::size_t>(k) % kHistory];
}

hal::Timestamp SimWorld::time() const {
  std::lock_guard lock(mutex_);
  return state_.time;
}

SimWorldState SimWorld::current() const {
  std::lock_guard lock(mutex_);
  return state_;
}

double SimWorld::robot_contact_s() const {
  std::lock_guard lock(mutex_);
  return static_cast<double>(robot_contact_steps_) * hal::to_seconds(config_.step);
}

hal::Timestamp SimWorld::last_held_at() const {
  std::lock_guard lock(mutex_);
  return last_held_at_;
}

std::uint64_t SimWorld::wall_contacts() const {
  std::lock_guard lock(mutex_);
  return wall_contacts_;
}

std::uint64_t SimWorld::history_misses() const {
  std::lock_guard lock(mutex_);
  return history_misses_;
}

void SimWorld::step_once(double dt) {
  step_robot(dt);
  step_ball(dt);
  check_goal();
  step_head(dt);
  const auto& k = config_.kidnap;
  // step_index_ counts the steps before this one: this step ends at (step_index_ + 1) dt.
  if (k.at_s >= 0.0 && step_index_ + 1 == std::max<std::int64_t>(1, std::llround(k.at_s / dt))) {
    state_.pose = k.to;
    state_.ball_held = false;
    ++kidnaps_;
  }
}

// Is the body at (x, y) in an inner wall or another robot?
bool SimWorld::blocked(double x, double y) const {
  const double r = config_.robot.body_radius_m;
  for (const auto& o : config_.other_robots) {
    if (std::hypot(x - o.position_m[0], y - o.position_m[1]) < r + o.radius_m) return true;
  }
  for (const auto& w : config_.field.walls) {
    const double dx = w.to[0] - w.from[0];
    const double dy = w.to[1] - w.from[1];
    const double len2 = dx * dx + dy * dy;
    const double t = len2 > 0.0 ? std::clamp(((x - w.from[0]) * dx + (y - w.from[1]) * dy) / len2, 0.0, 1.0) : 0.0;
    if (std::hypot(x - (w.from[0] + t * dx), y - (w.from[1] + t * dy)) < r) return true;
  }
  return false;
}

std::array<double, 2> SimWorld::contact_normal(double x, double y) const {
  double nearest = std::numeric_limits<double>::infinity();
  std::array<double, 2> normal{0.0, 0.0};
  const auto consider = [&](double px, double py, double gap) {
    const double d = std::hypot(x - px, y - py);
    if (!(gap < nearest) || !(d > 1e-12)) return;
    nearest = gap;
    normal = {(x - px) / d, (y - py) / d};
  };
  for (const auto& o : config_.other_robots) {
    consider(o.position_m[0], o.position_m[1], std::hypot(x - o.position_m[0], y - o.position_m[1]) - o.radius_m);
  }
  for (const auto& w : config_.field.walls) {
    const double dx = w.to[0] - w.from[0], dy = w.to[1] - w.from[1];
    const double len2 = dx * dx + dy * dy;
    const double t = len2 > 0.0 ? std::clamp(((x - w.from[0]) * dx + (y - w.from[1]) * dy) / len2, 0.0, 1.0) : 0.0;
    const double px = w.from[0] + t * dx, py = w.from[1] + t * dy;
    consider(px, py, std::hypot(x - px, y - py));
  }
  return normal;
}

double SimWorld::goal_speed(std::size_t wheel) const {
  if (!duty_driven_[wheel]) return command_[wheel];
  const auto& r = config_.robot;
  const double beyond = std::max(0.0, std::abs(duty_[wheel]) - r.motor_deadband) / (1.0 - r.motor_deadband);
  return std::copysign(beyond * r.motor_free_speed_rad_s, duty_[wheel]);
}

void SimWorld::step_robot(double dt) {
  const auto& r = config_.robot;
  const double alpha = r.motor_time_constant_s > 0.0 ? 1.0 - std::exp(-dt / r.motor_time_constant_s) : 1.0;
  // Each wheel's travel over the ground differs from its rim's: the fixed error of its
  // effective radius, the wandering slip (Ornstein-Uhlenbeck, stationary std slip_std,
  // correlation time kSlipCorrelation_s), and the Ball Blaster error whose variance is
  // k |ds| for a travel ds (paper 004, section 5.1), drawn per step so that it adds up
  // to k times the distance rolled.
  const double decay = dt / kSlipCorrelation_s;
  const double kick = r.slip_std * std::sqrt(2.0 * decay);
  auto& speed = state_.wheel_speed_rad_s;
  std::array<double, hal::kMaxWheels> travel{};
  for (std::size_t i = 0; i < kinematics_.wheel_count(); ++i) {
    speed[i] += alpha * (goal_speed(i) - speed[i]);
    state_.wheel_angle_rad[i] += speed[i] * dt;
    slip_[i] += -slip_[i] * decay + kick * unit_normal_(rng_);
    const double rim = speed[i] * r.wheels.wheel_radius_m * dt;
    travel[i] = rim * (1.0 + radius_error_[i] + slip_[i]) + std::sqrt(r.slip_k_m * std::abs(rim)) * unit_normal_(rng_);
  }
  // The body's displacement in its own frame, applied along the mid-step heading (the
  // exact arc for a differential drive to second order).
  const hal::BodyDelta d = kinematics_.displacement(travel);
  auto& pose = state_.pose;
  const double heading = pose.theta_rad + d.dtheta_rad / 2.0;
  const double x = pose.x_m + d.dx_m * std::cos(heading) - d.dy_m * std::sin(heading);
  const double y = pose.y_m + d.dx_m * std::sin(heading) + d.dy_m * std::cos(heading);
  pose.theta_rad = hal::wrap_angle(pose.theta_rad + d.dtheta_rad);
  state_.speed_m_s = d.dx_m / dt;
  state_.lateral_m_s = d.dy_m / dt;
  state_.turn_rad_s = d.dtheta_rad / dt;

  const double max_x = config_.field.length_m / 2.0 - r.body_radius_m;
  const double max_y = config_.field.width_m / 2.0 - r.body_radius_m;
  double cx = std::clamp(x, -max_x, max_x);
  double cy = std::clamp(y, -max_y, max_y);
  // Between a goal's posts the body may go on into the goal's recess.
  if ((cx != x || cy != y) && in_goal_recess(x, y, r.body_radius_m)) {
    cx = x;
    cy = y;
  } else if (in_goal_recess(pose.x_m, pose.y_m, r.body_radius_m) && !in_goal_recess(x, y, r.body_radius_m) &&
             (std::abs(x) > max_x || std::abs(y) > max_y)) {
    cx = pose.x_m;  // inside the recess, against its side or back: it stays
    cy = pose.y_m;
  }
  bool touching = cx != x || cy != y;
  for (const auto& o : config_.other_robots) {
    if (std::hypot(cx - o.position_m[0], cy - o.position_m[1]) < r.body_radius_m + o.radius_m) {
      ++robot_contact_steps_;
      break;
    }
  }
  if (blocked(cx, cy)) {  // an inner wall or a robot: the body slides along it, or stays
    const auto n = contact_normal(pose.x_m, pose.y_m);
    double mx = cx - pose.x_m, my = cy - pose.y_m;
    const double into = mx * n[0] + my * n[1];
    if (into < 0.0) {  // the part of the step into it is lost; the part along it is not
      mx -= into * n[0];
      my -= into * n[1];
    }
    cx = pose.x_m + mx;
    cy = pose.y_m + my;
    // The slide turned the step: it may no longer keep within the area's edge.
    const bool outside = (std::abs(cx) > max_x || std::abs(cy) > max_y) && !in_goal_recess(cx, cy, r.body_radius_m);
    if (outside || blocked(cx, cy)) {
      cx = pose.x_m;
      cy = pose.y_m;
    }
    touching = true;
  }
  if (touching) last_held_at_ = state_.time + config_.step;
  if (touching && !touching_wall_) ++wall_contacts_;
  touching_wall_ = touching;
  pose.x_m = cx;
  pose.y_m = cy;
}

void SimWorld::step_ball(double dt) {
  const auto& b = config_.ball;
  const auto& pose = state_.pose;
  const double reach = config_.robot.body_radius_m + b.radius_m;  // centre distance at contact
  const double c = std::cos(pose.theta_rad);
  const double s = std::sin(pose.theta_rad);
  auto& p = state_.ball_m;
  auto& v = state_.ball_velocity_m_s;
  if (state_.ball_held) {  // in the roller: carried in front of the robot
    p = {pose.x_m + c * reach, pose.y_m + s * reach};
    v = {c * state_.speed_m_s - s * state_.lateral_m_s, s * state_.speed_m_s + c * state_.lateral_m_s};
    // The body's turn rate from its wheels' speeds: the step's own displacement carries the
    // slip's noise, which is no force on the ball.
    const double turn = kinematics_.twist(hal::WheelSpeeds{state_.wheel_speed_rad_s}).omega_rad_s;
    if (std::abs(turn) <= b.roller_max_turn_rad_s) return;
    // Turned too fast: it slips out, flung along its circle round the robot's centre.
    state_.ball_held = false;
    v = {v[0] - s * reach * turn, v[1] + c * reach * turn};
    return;
  }
  // Rolling friction: a constant deceleration until it stops.
  const double speed = std::hypot(v[0], v[1]);
  if (speed > 0.0) {
    const double slower = std::max(0.0, speed - b.rolling_decel_m_s2 * dt);
    v = {v[0] * slower / speed, v[1] * slower / speed};
  }
  p = {p[0] + v[0] * dt, p[1] + v[1] * dt};
  // The robot: the ball is pushed out of the body and takes the body's speed along the
  // line of centres (plus a bounce of what it brought).
  const double dx = p[0] - pose.x_m;
  const double dy = p[1] - pose.y_m;
  const double d = std::hypot(dx, dy);
  if (d < reach && d > 1e-9) {
    const double nx = dx / d;
    const double ny = dy / d;
    p = {pose.x_m + nx * reach, pose.y_m + ny * reach};
    const double body_vx = c * state_.speed_m_s - s * state_.lateral_m_s;
    const double body_vy = s * state_.speed_m_s + c * state_.lateral_m_s;
    const double body_n = body_vx * nx + body_vy * ny;  // body speed toward the ball
    const double ball_n = v[0] * nx + v[1] * ny;
    if (ball_n < body_n) {
      const double new_n = body_n + (body_n - ball_n) * b.restitution;
      v = {v[0] + (new_n - ball_n) * nx, v[1] + (new_n - ball_n) * ny};
    }
    // The roller takes a ball that touches the front (within 30 degrees of the heading).
    if (roller_on_ && c * nx + s * ny > std::cos(0.52)) state_.ball_held = true;
  }
  // Inner walls: pushed back out of the wall and bounced, the speed into it reversed.
  for (const auto& w : config_.field.walls) {
    const double ex = w.to[0] - w.from[0], ey = w.to[1] - w.from[1];
    const double len2 = ex * ex + ey * ey;
    const double t = len2 > 0 ? std::clamp(((p[0] - w.from[0]) * ex + (p[1] - w.from[1]) * ey) / len2, 0.0, 1.0) : 0.0;
    const double qx = p[0] - (w.from[0] + t * ex), qy = p[1] - (w.from[1] + t * ey);
    const double q = std::hypot(qx, qy);
    if (q >= b.radius_m || q < 1e-12) continue;
    const double nx = qx / q, ny = qy / q;  // from the wall to the ball
    p = {p[0] + nx * (b.radius_m - q), p[1] + ny * (b.radius_m - q)};
    const double into = v[0] * nx + v[1] * ny;
    if (into < 0.0) v = {v[0] - (1.0 + b.restitution) * into * nx, v[1] - (1.0 + b.restitution) * into * ny};
  }
  // Other robots: the same bounce, off a circle.
  for (const auto& o : config_.other_robots) {
    const double qx = p[0] - o.position_m[0], qy = p[1] - o.position_m[1];
    const double q = std::hypot(qx, qy);
    const double reach_o = o.radius_m + b.radius_m;
    if (q >= reach_o || q < 1e-12) continue;
    const double nx = qx / q, ny = qy / q;
    p = {o.position_m[0] + nx * reach_o, o.position_m[1] + ny * reach_o};
    const double into = v[0] * nx + v[1] * ny;
    if (into < 0.0) v = {v[0] - (1.0 + b.restitution) * into * nx, v[1] - (1.0 + b.restitution) * into * ny};
  }
  // The area's edges last, so nothing pushes the ball through them: a bounce off walls,
  // else the ball stops at the carpet's edge; between a goal's posts it rolls on in.
  if (in_goal_recess(p[0], p[1], b.radius_m)) return;
  const std::array<double, 2> half = {config_.field.length_m / 2.0 - b.radius_m, config_.field.width_m / 2.0 - b.radius_m};
  for (std::size_t i = 0; i < 2; ++i) {
    if (std::abs(p[i]) > half[i]) {
      p[i] = std::copysign(half[i], p[i]);
      v[i] = config_.field.walled ? -v[i] * b.restitution : 0.0;
    }
  }
}

// Is a disc of `radius` at (x, y) inside a goal's recess: between its posts, from the
// goal line (which it may overlap by its radius) back to the goal's back?
bool SimWorld::in_goal_recess(double x, double y, double radius) const {
  for (const auto& g : config_.goals) {
    const double c = std::cos(g.facing_rad), s = std::sin(g.facing_rad);
    const double dx = x - g.center[0], dy = y - g.center[1];
    const double into = c * dx + s * dy;     // into the field from the goal line
    const double across = -s * dx + c * dy;  // along the goal line
    if (into <= radius && into >= -g.depth_m + radius && std::abs(across) <= g.width_m / 2.0 - radius) return true;
  }
  return false;
}

// Is a point of the area's edge between a goal's posts?
bool SimWorld::in_goal_mouth(double x, double y) const {
  for (const auto& g : config_.goals) {
    const double c = std::cos(g.facing_rad), s = std::sin(g.facing_rad);
    const double dx = x - g.center[0], dy = y - g.center[1];
    if (std::abs(c * dx + s * dy) < 1e-6 && std::abs(-s * dx + c * dy) < g.width_m / 2.0) return true;
  }
  return false;
}

// A ball wholly behind a goal line, between the posts, is a goal.
void SimWorld::check_goal() {
  const auto& p = state_.ball_m;
  for (std::size_t i = 0; i < config_.goals.size(); ++i) {
    const auto& g = config_.goals[i];
    const double c = std::cos(g.facing_rad), s = std::sin(g.facing_rad);
    const double dx = p[0] - g.center[0], dy = p[1] - g.center[1];
    const double into = c * dx + s * dy;
    const double across = -s * dx + c * dy;
    if (into >= -config_.ball.radius_m || std::abs(across) > g.width_m / 2.0) continue;
    if (goal_events_.size() < kMaxGoalEvents) goal_events_.push_back({state_.time + config_.step, i, state_.ball_held});
    ++goals_;
    respawn_ball();
    return;
  }
}

// The referee puts the ball down at a random spot in the middle of the field (the middle
// 60% of each side), away from the robot and from other robots.
void SimWorld::respawn_ball() {
  state_.ball_held = false;
  state_.ball_velocity_m_s = {0.0, 0.0};
  std::uniform_real_distribution<double> ux(-0.3 * config_.field.length_m, 0.3 * config_.field.length_m);
  std::uniform_real_distribution<double> uy(-0.3 * config_.field.width_m, 0.3 * config_.field.width_m);
  const double keep_off = config_.robot.body_radius_m + config_.ball.radius_m + 0.2;
  std::array<double, 2> at{0.0, 0.0};
  for (int attempt = 0; attempt < 32; ++attempt) {
    at = {ux(rng_), uy(rng_)};
    bool clear = std::hypot(at[0] - state_.pose.x_m, at[1] - state_.pose.y_m) > keep_off;
    for (const auto& o : config_.other_robots) {
      clear = clear && std::hypot(at[0] - o.position_m[0], at[1] - o.position_m[1]) > o.radius_m + 0.1;
    }
    if (clear) break;
  }
  state_.ball_m = at;
}

void SimWorld::step_head(double dt) {
  const double max_step = head_speed_ * dt;
  auto move = [max_step](double& at, double goal) {
    const double d = goal - at;
    if (std::abs(d) <= max_step) {
      at = goal;
    } else {
      at += std::copysign(max_step, d);
    }
  };
  move(state_.head_pan_rad, head_goal_[0]);
  move(state_.head_tilt_rad, head_goal_[1]);
  state_.head_moving = state_.head_pan_rad != head_goal_[0] || state_.head_tilt_rad != head_goal_[1];
}

double SimWorld::distance_to_obstacle(double x_m, double y_m, double bearing_rad) const {
  const double dx = std::cos(bearing_rad);
  const double dy = std::sin(bearing_rad);
  double best = std::numeric_limits<double>::infinity();
  // Ray (x, y) + t (dx, dy) against the segment from + u (to - from), 0 <= u <= 1.
  const auto hit = [&](const SimWall& w) {
    const double ex = w.to[0] - w.from[0];
    const double ey = w.to[1] - w.from[1];
    const double denom = dx * ey - dy * ex;
    if (std::abs(denom) < 1e-12) return;
    const double fx = w.from[0] - x_m;
    const double fy = w.from[1] - y_m;
    const double t = (fx * ey - fy * ex) / denom;
    const double u = (fx * dy - fy * dx) / denom;
    if (t >= 0.0 && u >= 0.0 && u <= 1.0) best = std::min(best, t);
  };
  if (config_.field.walled) {
    const double hx = config_.field.length_m / 2.0;
    const double hy = config_.field.width_m / 2.0;
    double edge = std::numeric_limits<double>::infinity();
    if (dx > 1e-12) edge = std::min(edge, (hx - x_m) / dx);
    if (dx < -1e-12) edge = std::min(edge, (-hx - x_m) / dx);
    if (dy > 1e-12) edge = std::min(edge, (hy - y_m) / dy);
    if (dy < -1e-12) edge = std::min(edge, (-hy - y_m) / dy);
    // Between a goal's posts there is no wall: the ray goes on to the goal's back or sides.
    if (!in_goal_mouth(x_m + edge * dx, y_m + edge * dy)) best = std::min(best, edge);
    for (const auto& w : recess_walls_) hit(w);
  }
  for (const auto& w : config_.field.walls) hit(w);
  for (const auto& o : config_.other_robots) {
    // |p + t d - c| = r: the nearer root ahead of the ray.
    const double fx = x_m - o.position_m[0], fy = y_m - o.position_m[1];
    const double b = fx * dx + fy * dy;
    const double disc = b * b - (fx * fx + fy * fy - o.radius_m * o.radius_m);
    if (disc < 0.0) continue;
    const double root = std::sqrt(disc);
    const double t = -b - root >= 0.0 ? -b - root : -b + root;  // inside the circle: the far side
    if (t >= 0.0) best = std::min(best, t);
  }
  return std::max(best, 0.0);
}

}  // namespace touchline::mocks
