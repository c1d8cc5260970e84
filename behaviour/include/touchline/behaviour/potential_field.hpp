#pragma once
// The Ball Blaster report's advanced strategy (paper 004, section 3.2): the robot drives
// down a potential field. The target (the ball, or the goal) attracts; the walls and
// obstacles repel; and the potential depends on the whole pose, orientation included, so
// that driving along a wall costs nothing while facing it costs most ("not including
// orientation ... implies obvious troubles with driving closely along walls").
//
//   U(x, y, theta) = k_a |p - t|
//                  + sum over obstacles o within d0 of the body:
//                      k_r / 2 (1/d - 1/d0)^2 (1 + cos phi) / 2
//
// with d the gap between the body and o, and phi the angle between the heading and the
// direction to o. The report gives no functions; these are the usual cone attraction and
// Khatib's repulsion, weighted by the heading. The robot turns towards the descent
// direction -grad U (central differences) and drives on as it faces it. A repulsion
// straight against the attraction leaves a saddle in front of an obstacle; a tangential
// push (a vortex, not from a potential) slides the robot round it, to the target's side.
//
// The walls come from the field; the obstacles from the sonar: each echo closer than
// `sonar_memory_m` is placed on the field and kept for `obstacle_memory_s` (at most
// kObstacles of them, the oldest replaced). A place where the robot was stopped by
// something it did not see (a stall: an opponent the sonar's cone missed) is kept
// longer, `contact_memory_s`, among kContacts of its own, so the echoes that come fifty
// times a second do not push it out. Allocation-free.

#include <array>
#include <cstddef>

#include "touchline/hal/geometry.hpp"
#include "touchline/hal/kinematics.hpp"
#include "touchline/hal/time.hpp"

namespace touchline::behaviour {

struct PotentialFieldConfig {
  double field_length_m = 0.0;  // walls at x = +-length/2, y = +-width/2
  double field_width_m = 0.0;
  double body_radius_m = 0.1;
  double attraction = 1.0;        // k_a: the pull, per metre of distance
  double repulsion = 0.004;       // k_r
  double influence_m = 0.2;       // d0: an obstacle farther than this from the body does not push
  double vortex = 1.0;            // the tangential push, as a share of the repulsion
  double obstacle_memory_s = 2.0;
  double contact_memory_s = 10.0;
  double sonar_memory_m = 0.5;    // echoes closer than this become obstacles
  double heading_gain_per_s = 3.0;
};

class PotentialField {
 public:
  static constexpr std::size_t kObstacles = 16;
  static constexpr std::size_t kContacts = 4;

  // Throws std::invalid_argument for a field without size or a non-positive influence.
  explicit PotentialField(const PotentialFieldConfig& config);

  // An echo `range_m` ahead of a sonar `forward_m` ahead of the centre of a robot at `pose`.
  void add_echo(hal::Timestamp now, const hal::Pose2& pose, double forward_m, double range_m);

  // Something at `at` (field frame) stopped the robot.
  void add_contact(hal::Timestamp now, std::array<double, 2> at);

  // The potential at `pose` for `target` (the gap of set_gap() in its wall, if any).
  double potential(const hal::Pose2& pose, std::array<double, 2> target, hal::Timestamp now) const;

  // Down the field at up to `speed`, turning at up to `max_turn`.
  hal::BodyTwist twist(const hal::Pose2& pose, std::array<double, 2> target, hal::Timestamp now, double speed,
                       double max_turn) const;

  // The target's goal mouth, a gap in its wall (and no repulsion from the goal's posts).
  void set_gap(std::array<double, 2> center, double width_m);
  void clear_gap() { gap_width_m_ = 0.0; }
  // The echoes and contacts remembered at `now`.
  std::size_t obstacles(hal::Timestamp now) const;

 private:
  // The repulsion of the walls and the remembered obstacles, and its tangential push, at
  // (x, y) for a robot facing theta; the target decides the push's side.
  double repulsion(double x, double y, double theta, hal::Timestamp now) const;
  double wall_term(double gap_m, double bearing_rad, double theta) const;

  PotentialFieldConfig config_;
  // Echoes first, then contacts; each kept until its expiry.
  std::array<std::array<double, 2>, kObstacles + kContacts> obstacle_{};
  std::array<hal::Timestamp, kObstacles + kContacts> expires_at_{};
  std::array<bool, kObstacles + kContacts> used_{};
  std::size_t next_ = 0;
  std::size_t next_contact_ = 0;
  std::array<double, 2> gap_center_{};
  double gap_width_m_ = 0.0;
};

}  // namespace touchline::behaviour
