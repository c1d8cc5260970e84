#pragma once
// Is the robot stuck? Its wheels say it drives forward, but what it sees ahead does not
// come nearer. A body held by another robot (or a post) while its wheels turn on the
// carpet has odometry that runs away: the robot must notice, back off, and tell its
// filter that the travel was not made.
//
// The view is the forward sonar's range, against what the field's walls would give from
// the pose the robot believes (the cone's axis and two edges, the nearest of them; the
// goals' recesses are walls too). Over the wheels' last min_travel_m of travel the
// difference, measured less predicted, against the travel, is flat when the robot moves:
// the echo comes nearer as the prediction does. When it is held the echo stays where it
// was (the wall behind an opponent the cone misses) while the believed pose drives on:
// the difference rises at the walls' rate. The slope is the least-squares fit over the
// window's samples, so one echo's noise does not decide.
//
// An edge ray that meets a wall at a grazing angle comes nearer hardly at all however fast
// the robot drives (by cos(gamma) / cos(beta) of the travel, gamma the heading's angle to
// the wall's normal, beta the ray's), so a window is judged only while the predicted echo
// comes nearer by min_expected_rate of the travel at least, from the believed pose and
// from poses a margin to either side of it and turned by a margin (near a post the
// nearest echo may come off another wall than the believed pose says). Something against the front
// reads "too near" (kTooNear) throughout: that is a stall whatever the sonar faces.
//
// A window is judged only when the wheels drove its travel along one heading (the beam
// pointed the same way) within window_s, and every sample has an echo. A beam that passed
// from one object to another is not judged: neither the echo nor the prediction may jump
// from one sample to the next, the echo may not be nearer than the walls' where the window
// starts (by 5 cm: it would come off something else, or the pose would be too far off), and
// the fit must be good. Allocation-free.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "touchline/hal/geometry.hpp"
#include "touchline/hal/time.hpp"

namespace touchline::behaviour {

// A straight piece of the field's walls (a goal's back or side, the edge beside it).
struct WallSegment {
  std::array<double, 2> from{};
  std::array<double, 2> to{};
};

struct StallDetectorConfig {
  static constexpr std::size_t kMaxWalls = 24;

  // The window is the wheels' last min_travel_m of travel ahead, if they drove it within
  // window_s: about 0.33 s at the Ball Blaster's cruise, 0.83 s at its creep.
  double window_s = 1.0;
  double min_travel_m = 0.1;
  double max_turn_rad = 0.15;    // the heading's change over the window, to judge it
  // Stalled when measured less predicted rises faster than this share of the walls' rate:
  // the echo came nearer by less than 1 - share of what the walls predict.
  double stalled_share = 0.7;
  double max_residual_m = 0.03;  // the fit's RMS residual above this: another echo, not judged
  // The field's walls, the goals' recesses included (none: unknown, and only "too near"
  // is judged); the sonar, ahead of the centre, and its cone.
  std::array<WallSegment, kMaxWalls> walls{};
  std::size_t wall_count = 0;
  double sonar_forward_m = 0.1;
  double sonar_half_fov_rad = 0.26;
  double min_expected_rate = 0.8;  // the nearest echo must come nearer by this share of the travel
  // ... from every pose within these of the believed one (it is a few centimetres off).
  double pose_margin_m = 0.04;      // to either side
  double heading_margin_rad = 0.05;
};

struct Stall {
  std::uint64_t number = 0;  // 1 for the first stall found, and so on
  hal::Timestamp from;      // the window the wheels turned without the robot moving
  hal::Timestamp to;
  double wheel_travel_m = 0.0;  // what the wheels claimed over it
};

// The four walls of a rectangular field, x = +-length/2 and y = +-width/2, without goals.
void set_rectangle_walls(StallDetectorConfig& config, double length_m, double width_m);

// The nearest echo off the walls a sonar should get, and how much nearer it comes per
// metre driven ahead: 1 on the axis, cos(gamma) / cos(beta) on an edge. Infinity and 0
// without walls.
struct WallEcho {
  double range_m = HUGE_VAL;
  double rate = 0.0;
};

class StallDetector {
 public:
  static constexpr std::size_t kSamples = 64;
  // The sonar's reading when it has an echo nearer than its minimum range.
  static constexpr double kTooNear = 0.0;

  // Throws std::invalid_argument for a non-positive window, travel, turn, residual or
  // expected rate, a share outside (0, 1), a negative cone, or too many walls.
  explicit StallDetector(const StallDetectorConfig& config = {});

  // One cycle: the wheels' own pose (dead reckoning, uncorrected: a filter's corrections
  // are not travel), the pose the robot believes (to know which wall the sonar faces),
  // and the sonar's range ahead: kTooNear for an echo inside its minimum range, infinity
  // for none. True when this cycle finds a stall; the samples are then cleared, so the
  // next stall needs a window of its own.
  bool update(hal::Timestamp now, const hal::Pose2& wheel_pose, const hal::Pose2& pose, double sonar_m);

  // The cone's nearest wall echo from `pose` (its axis and its two edges).
  WallEcho expected_echo(const hal::Pose2& pose) const;

  const Stall& last() const { return last_; }
  std::uint64_t stalls() const { return stalls_; }
  void clear() { count_ = 0; }

 private:
  struct Sample {
    hal::Timestamp time;
    hal::Pose2 pose;
    double range_m = 0.0;
    double predicted_m = 0.0;  // the walls' echo, from the believed pose
    double rate = 0.0;         // and how fast it should come nearer
    double slowest_rate = 0.0;  // the slowest of that from the poses within the margins
  };
  bool judge(hal::Timestamp now);

  StallDetectorConfig config_;
  std::array<Sample, kSamples> samples_{};
  std::size_t next_ = 0;
  std::size_t count_ = 0;
  Stall last_;
  std::uint64_t stalls_ = 0;
};

}  // namespace touchline::behaviour
