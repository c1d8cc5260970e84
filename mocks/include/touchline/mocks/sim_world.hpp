#pragma once
// The simulated world: one owner of the truth that every mock device reads.
//
// Physics steps on a fixed grid (1 ms by default) from the world's start time, whatever
// the times at which devices ask, so the trajectory depends only on the commands and the
// seed: the same board and seed give the same match. A device calls advance_to(now)
// before it samples.
//
// Devices may read the world from the executive's threads at once (a slow rate group in
// its own thread reads at its release time, which may be behind the world's time), so
// the world is locked per call and keeps a few seconds of history: a read at a past time
// gets the state of that time, and so the same answer in real time as in virtual time.
// Commands apply from the later of their time and the world's: deterministic as long as
// they come from the tick thread at its release, which the executive ensures (only tasks
// without actuators run in threads of their own).
// The lock is a simulation artefact; no real backend shares one with another thread.
//
// The robot is a differential drive or an omni base (hal/kinematics.hpp). Each wheel
// follows its commanded speed through a first-order motor lag; the ground moves under
// each wheel with a random slip, so the encoders (which count wheel rotation) and the
// true motion drift apart, as on a real field. Slip has two parts: the Ball Blaster
// report's error model (paper 004, section 5.1), a random error in each wheel's travel
// whose variance grows as k times the distance it rolled, and a slowly wandering relative
// error (an Ornstein-Uhlenbeck process) for carpet that grips unevenly. The field is a
// walled rectangle centred on the origin. At a wall, an inner wall or another robot the
// body loses the part of its motion into it and slides on with the part along it, while
// its wheels keep turning: driving straight at it, the body stays where it is.

#include <array>
#include <cstdint>
#include <limits>
#include <mutex>
#include <random>
#include <vector>
#include <string_view>

#include "touchline/field/field.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/hal/kinematics.hpp"
#include "touchline/hal/time.hpp"
#include "touchline/hal/wheel_drive.hpp"

namespace touchline::mocks {

struct SimWall {
  std::array<double, 2> from{};
  std::array<double, 2> to{};
};

struct SimFieldBounds {
  double length_m = 0.0;  // the area along x, edges at +-length/2
  double width_m = 0.0;   // along y, edges at +-width/2
  bool walled = true;     // walls at the edges: sonar sees them, the ball bounces off them
  std::vector<SimWall> walls;  // inner walls (rooms): robots slide along them, sonar sees them
};

// Another robot standing on the field (an opponent, a team mate): a cylinder that the
// robot slides round (it does not give way), the ball bounces off, sonar sees and cameras
// render.
struct SimOtherRobot {
  std::array<double, 2> position_m{};
  double radius_m = 0.09;
  double height_m = 0.2;
};

// A QR code held up in the world that is not on the robot's map (another team's, a
// misprint, a copy of a real landmark's put somewhere else): the cameras render it as they
// do the field's coded landmarks, and nothing else knows of it. Its `payload` is the text
// it encodes, which need not be a valid landmark payload.
using SimForeignCode = field::CodedLandmark;

struct SimBallConfig {
  std::array<double, 2> start_m{0.0, 0.0};
  double radius_m = 0.021;            // a golf ball, as the small leagues use
  double rolling_decel_m_s2 = 0.3;    // rolling friction on carpet
  double restitution = 0.6;           // of the speed, at a wall or the robot
  // A held ball slips out of the roller when the robot turns faster than this (the Ball
  // Blaster report, 3.1: "extra care had to be taken not to drop the ball while turning").
  double roller_max_turn_rad_s = std::numeric_limits<double>::infinity();
};

// A goal: the ball scores when the whole of it crosses the goal line between the posts.
// A goal in the area's edge is a recess `depth_m` deep between its posts, which the ball
// and the robot may enter. After a goal the referee puts the ball back on the field.
struct SimGoal {
  std::array<double, 2> center{};  // the middle of the goal line
  double facing_rad = 0.0;         // from the goal into the field
  double width_m = 0.0;            // between the posts
  double depth_m = 0.0;
};

struct SimGoalEvent {
  hal::Timestamp time;
  std::size_t goal = 0;  // index into SimWorldConfig::goals
  bool carried = false;  // the ball was in the roller as it crossed the line
};

struct SimHeadConfig {
  double max_speed_rad_s = 5.0;  // the servos' speed limit
};

// The robot is carried away and put down elsewhere (a referee's pick-up, a collision).
struct SimKidnap {
  double at_s = -1.0;  // seconds after the start; negative: never
  hal::Pose2 to;
};

struct SimRobotConfig {
  hal::Pose2 start;
  hal::WheelGeometry wheels;            // base, wheel count, radius, base or circle radius
  double body_radius_m = 0.1;           // for contact with the walls
  double motor_time_constant_s = 0.05;  // wheel speed lag
  // A wheel driven by duty (command_wheel_duty) heads for the free speed times the duty
  // beyond the deadband (static friction holds the wheel below it): a DC motor's steady
  // speed is close to linear in its voltage once it turns.
  double motor_free_speed_rad_s = 40.0;
  double motor_deadband = 0.05;         // share of full duty that does not yet turn the wheel
  double slip_k_m = 0.0005;             // Ball Blaster k: variance of a wheel's travel per metre rolled
  double slip_std = 0.02;               // relative std of each wheel's ground speed (wandering)
  double radius_error_std = 0.005;      // relative std of each wheel's true radius vs the nominal
};

struct SimWorldConfig {
  SimFieldBounds field;
  SimRobotConfig robot;
  SimBallConfig ball;
  SimHeadConfig head;
  SimKidnap kidnap;
  std::vector<SimOtherRobot> other_robots;
  std::vector<SimForeignCode> foreign_codes;
  std::vector<SimGoal> goals;
  std::uint64_t seed = 1;
  hal::Duration step = std::chrono::milliseconds(1);
  hal::Timestamp start;
};

// What the world was at one instant of its 1 ms grid.
struct SimWorldState {
  hal::Timestamp time;
  hal::Pose2 pose;
  std::array<double, hal::kMaxWheels> wheel_angle_rad{};  // total rotation since the start (ideal encoder)
  std::array<double, hal::kMaxWheels> wheel_speed_rad_s{};
  double speed_m_s = 0.0;      // the body's ground speed along its heading
  double lateral_m_s = 0.0;    // and to its left (omni bases only)
  double turn_rad_s = 0.0;
  std::array<double, 2> ball_m{};
  std::array<double, 2> ball_velocity_m_s{};
  bool ball_held = false;      // by the roller
  double head_pan_rad = 0.0;   // the pan/tilt head's true angles
  double head_tilt_rad = 0.0;
  bool head_moving = false;
};

class SimWorld {
 public:
  static constexpr std::size_t kHistory = 4096;  // grid steps kept for reads at past times

  // Throws std::invalid_argument for a configuration that cannot be simulated.
  explicit SimWorld(const SimWorldConfig& config);

  // Moves the start (and so the grid) to `t`, before anything has happened; throws
  // std::logic_error once the world has stepped.
  void set_start(hal::Timestamp t);

  // Steps the physics to the last grid point at or before `t`. Never goes back.
  void advance_to(hal::Timestamp t);
  hal::Timestamp time() const;

  // The state at the last grid point at or before `t`: stepped to it when `t` is ahead,
  // from the history when it is behind (the oldest kept state when it is older still,
  // counted in history_misses()).
  SimWorldState state_at(hal::Timestamp t);
  // New wheel speed goals from time `t` on (the world is first stepped to `t`).
  void command_wheel_speeds(hal::Timestamp t, const hal::WheelSpeeds& speeds);
  // The same for a differential drive's two wheels.
  void command_wheel_speeds(hal::Timestamp t, double left_rad_s, double right_rad_s);
  // A motor duty for one wheel from `t` on (-1..1, the PWM a real H-bridge would get):
  // that wheel follows the motor model instead of a speed goal until the next
  // command_wheel_speeds().
  void command_wheel_duty(hal::Timestamp t, std::size_t wheel, double duty);
  // New head goals from `t` on, reached at `speed_rad_s` (0: the head's maximum).
  void command_head(hal::Timestamp t, double pan_rad, double tilt_rad, double speed_rad_s);
  // The roller on or off from `t` on; while on, a ball that touches the robot's front is held.
  void command_roller(hal::Timestamp t, bool on);

  SimWorldState current() const;
  hal::Pose2 robot_pose() const { return current().pose; }
  std::array<double, 2> ball_m() const { return current().ball_m; }
  // Times the robot touched a wall.
  std::uint64_t wall_contacts() const;
  // How long the body has been held by another robot (it would have moved into it).
  double robot_contact_s() const;
  // The end of the latest step in which the body was held (by a wall, or another robot):
  // it would have moved into it. The start time if never.
  hal::Timestamp last_held_at() const;
  std::uint64_t history_misses() const;
  std::uint64_t kidnaps() const;
  // Every goal so far, in order (the first kMaxGoalEvents; goals() counts them all).
  std::vector<SimGoalEvent> goal_events() const;
  std::uint64_t goals() const;
  static constexpr std::size_t kMaxGoalEvents = 1024;

  // Distance from (x, y) along `bearing_rad` (field frame) to the nearest wall or other
  // robot; infinite when nothing is there.
  double distance_to_obstacle(double x_m, double y_m, double bearing_rad) const;

  const SimWorldConfig& config() const { return config_; }
  // A seed for one device's noise, independent of the other devices' draws, so adding a
  // device to a board does not change the noise of the others.
  std::uint64_t device_seed(std::string_view device_name) const;

 private:
  void advance_locked(hal::Timestamp t);
  void step_once(double dt);
  void step_robot(double dt);
  double goal_speed(std::size_t wheel) const;
  void step_ball(double dt);
  void step_head(double dt);
  bool blocked(double x, double y) const;
  // The unit normal, pointing to (x, y), of the inner wall or robot nearest to a body at
  // (x, y); (0, 0) when there is none.
  std::array<double, 2> contact_normal(double x, double y) const;
  bool in_goal_recess(double x, double y, double radius) const;
  bool in_goal_mouth(double x, double y) const;
  void check_goal();
  void respawn_ball();
  static constexpr double kSlipCorrelation_s = 0.1;

  SimWorldConfig config_;
  mutable std::mutex mutex_;
  SimWorldState state_;
  std::int64_t step_index_ = 0;  // grid steps since the start
  std::vector<SimWorldState> history_;  // ring, indexed by step_index_ % kHistory
  hal::WheelKinematics kinematics_;
  std::array<double, hal::kMaxWheels> command_{};
  std::array<double, hal::kMaxWheels> duty_{};
  std::array<bool, hal::kMaxWheels> duty_driven_{};
  std::array<double, hal::kMaxWheels> slip_{};
  std::array<double, hal::kMaxWheels> radius_error_{};
  std::uint64_t wall_contacts_ = 0;
  std::uint64_t robot_contact_steps_ = 0;
  hal::Timestamp last_held_at_{};
  std::uint64_t history_misses_ = 0;
  std::uint64_t kidnaps_ = 0;
  std::vector<SimGoalEvent> goal_events_;  // reserved to kMaxGoalEvents
  std::vector<SimWall> recess_walls_;      // each goal's sides and back
  std::uint64_t goals_ = 0;
  bool roller_on_ = false;
  std::array<double, 2> head_goal_{};
  double head_speed_ = 0.0;
  bool touching_wall_ = false;
  std::mt19937_64 rng_;
  std::normal_distribution<double> unit_normal_{0.0, 1.0};
};

}  // namespace touchline::mocks
