#include "touchline/localization/robot_localizer.hpp"

#include "touchline/localization/landmark_pair_fix.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace touchline::localization {

namespace {
bool positive(double v) { return std::isfinite(v) && v > 0.0; }
bool non_negative(double v) { return std::isfinite(v) && v >= 0.0; }
}  // namespace

RobotLocalizer::RobotLocalizer(const RobotLocalizerConfig& config, const field::Field& field) : config_(config) {
  if (config.multi_hypothesis) {
    MultiHypothesisConfig mh = config.hypotheses;
    mh.filter = config.filter;
    multi_ = std::make_unique<MultiHypothesisFilter>(mh);
  } else {
    filter_.emplace(config.filter);
  }
  if (!std::isfinite(config.compass_offset_rad) || !non_negative(config.compass_min_std_rad) ||
      !positive(config.corner_range_rel_std) || !non_negative(config.corner_range_min_std_m) ||
      !positive(config.corner_bearing_std_rad) || !positive(config.pole_bearing_std_rad) ||
      !std::isfinite(config.camera_forward_m)) {
    throw std::invalid_argument("localization: the compass offset and the measurement noises must be finite, the "
                                "noises positive");
  }
  if (field.goals.size() > kMaxGoals) {
    throw std::invalid_argument("localization: the field has " + std::to_string(field.goals.size()) +
                                " goals; the percepts carry at most " + std::to_string(kMaxGoals));
  }
  if (field.poles.size() > poles_.size()) {
    throw std::invalid_argument("localization: the field has " + std::to_string(field.poles.size()) +
                                " poles; the percepts carry at most " + std::to_string(poles_.size()));
  }
  if (config.use_candidates) {
    if (!positive(config.candidate_bearing_std_rad) || !positive(config.candidate_gate_rad)) {
      throw std::invalid_argument("localization: the candidates' bearing noise and gate must be positive");
    }
    if (field.coded_landmarks.size() > codes_.size()) {
      throw std::invalid_argument("localization: the field has " + std::to_string(field.coded_landmarks.size()) +
                                  " coded landmarks; the candidates are matched to at most " +
                                  std::to_string(codes_.size()));
    }
    for (const auto& c : field.coded_landmarks) codes_[code_count_++] = {{c.center[0], c.center[1]}, c.facing_rad};
  }
  pole_count_ = field.poles.size();
  for (std::size_t i = 0; i < pole_count_; ++i) poles_[i] = field.poles[i].position;
  goal_count_ = field.goals.size();
  for (std::size_t i = 0; i < goal_count_; ++i) goals_[i] = field::goal_mouth(field.goals[i]);
  if (config.ballblaster) {
    ballblaster_.emplace(config.ballblaster->ekf, goal_corners(field));
    corner_vision_ = config.ballblaster->vision;
  }
}

void RobotLocalizer::count(MeasurementCounts& c, FilterOutcome outcome) {
  ++c.offered;
  if (outcome == FilterOutcome::accepted) {
    ++c.accepted;
  } else {
    ++c.rejected;
  }
}

void RobotLocalizer::add_odometry(const OdometrySteps& steps) {
  if (steps.size() == 0) return;
  if (!started_) {
    // The odometry's first step begins where the robot starts.
    started_ = true;
    stamp_ = steps[0].begin;
    (void)(multi_ ? multi_->reset(config_.start, steps[0].begin) : filter_->reset(config_.start, steps[0].begin));
    odometry_pose_ = config_.start.pose;  // dead reckoning starts there too
    if (ballblaster_) (void)ballblaster_->reset(config_.start);
    last_step_ = steps[0].sequence - 1;
  }
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const OdometryStep& s = steps[i];
    if (s.sequence <= last_step_) continue;
    counters_.odometry_steps_lost += s.sequence - last_step_ - 1;
    last_step_ = s.sequence;
    odometry_pose_ = s.odometry_pose;
    ++counters_.odometry_steps;
    stamp_ = s.increment.stamp;
    const FilterOutcome predicted = multi_ ? multi_->predict(s.increment) : filter_->predict(s.increment);
    if (predicted != FilterOutcome::accepted) ++counters_.odometry_rejected;
    if (ballblaster_) {
      // A differential drive's step as its wheels' travels (5.1's ds_r, ds_l): ds along
      // the mid-step heading and dtheta = (ds_r - ds_l) / b. A step composed of several
      // increments has a sideways part of second order in its turn, dropped here.
      const double half = ballblaster_->config().wheel_base_m * s.increment.dtheta_rad / 2.0;
      (void)ballblaster_->predict({s.increment.dx_m + half, s.increment.dx_m - half});
    }
  }
}

hal::Pose2 RobotLocalizer::correction() const {
  return hal::compose(estimate().pose, hal::inverse(odometry_pose_));
}

void RobotLocalizer::add_compass(const hal::CompassSample& sample) {
  if (!config_.use_compass || !started_) return;
  if (have_compass_ && !(sample.stamp > last_compass_)) return;
  have_compass_ = true;
  last_compass_ = sample.stamp;
  CompassMeasurement m;
  m.stamp = sample.stamp;
  m.heading_rad = hal::wrap_angle(sample.heading_rad - config_.compass_offset_rad);
  m.variance_rad2 = std::max(sample.variance_rad2, config_.compass_min_std_rad * config_.compass_min_std_rad);
  count(counters_.compass, update(m));
}

void RobotLocalizer::add_percepts(const vision::Percepts& p) {
  if (!started_) return;
  if (have_frame_ && p.sequence <= last_frame_) return;
  if (have_frame_) counters_.frames_missed += p.sequence - last_frame_ - 1;
  have_frame_ = true;
  last_frame_ = p.sequence;
  if (p.outcome != vision::FrameOutcome::processed) return;
  ++counters_.frames;
  if (config_.use_poles) {
    for (std::size_t i = 0; i < p.pole_count && i < p.poles.size(); ++i) {
      const auto& pole = p.poles[i];
      // A pole cut by the frame's edge has no centre to take the bearing of (AVBSLS 4.2).
      if (!pole.observation.complete || pole.field_index >= pole_count_) continue;
      BearingMeasurement m;
      m.stamp = p.capture_time;
      m.landmark_x_m = poles_[pole.field_index][0];
      m.landmark_y_m = poles_[pole.field_index][1];
      m.bearing_rad = pole.bearing_rad;
      m.variance_rad2 = config_.pole_bearing_std_rad * config_.pole_bearing_std_rad;
      m.sensor_forward_m = config_.camera_forward_m;
      count(counters_.poles, update(m));
    }
  }
  if (!config_.use_goal_corners) return;
  const auto corner = [&](const vision::FloorPointSighting& c,
                          const field::Point2& at) -> std::optional<RangeBearingMeasurement> {
    if (!c.seen || !c.on_floor) return std::nullopt;
    const double range_std = std::max(config_.corner_range_rel_std * c.distance_m, config_.corner_range_min_std_m);
    RangeBearingMeasurement m;
    m.stamp = p.capture_time;
    m.landmark_x_m = at[0];
    m.landmark_y_m = at[1];
    m.range_m = c.distance_m;
    m.bearing_rad = c.bearing_rad;
    m.covariance = {range_std * range_std, 0.0, 0.0, config_.corner_bearing_std_rad * config_.corner_bearing_std_rad};
    count(counters_.goal_corners, update(m));
    return m;
  };
  for (std::size_t i = 0; i < p.goal_count && i < p.goals.size(); ++i) {
    const auto& g = p.goals[i];
    if (g.field_index >= goal_count_) continue;  // the pipeline knows only the field's goals
    const auto left = corner(g.left, goals_[g.field_index].left);
    const auto right = corner(g.right, goals_[g.field_index].right);
    // The pair as one fix, for a hypothesis to start from: only the multi-hypothesis
    // filter takes it (a single filter would count the same corners twice).
    if (multi_ && left && right) {
      const PoseFix fix = landmark_pair_fix(*left, *right);
      if (fix.valid()) count(counters_.goal_pair_fixes, multi_->update(fix));
    }
  }
  if (ballblaster_) {
    std::array<CornerObservation, 2 * vision::Percepts::kMaxGoals> seen{};
    const std::size_t n = corner_observations(*corner_vision_, p, seen);
    for (std::size_t i = 0; i < n; ++i) {
      const CornerMatch m = ballblaster_->update(seen[i]);
      count(counters_.ballblaster_corners, m.outcome);
    }
  }
}

void RobotLocalizer::add_fix(const PoseFix& fix) {
  if (!started_ || !fix.valid()) return;
  count(counters_.fixes, update(fix));
}

void RobotLocalizer::add_range_bearing(hal::Timestamp stamp, const field::Point2& landmark, double range_m,
                                       double range_std_m, double bearing_rad, double bearing_std_rad) {
  if (!started_) return;
  RangeBearingMeasurement m;
  m.stamp = stamp;
  m.landmark_x_m = landmark[0];
  m.landmark_y_m = landmark[1];
  m.range_m = range_m;
  m.bearing_rad = bearing_rad;
  m.covariance = {range_std_m * range_std_m, 0.0, 0.0, bearing_std_rad * bearing_std_rad};
  count(counters_.fixes, update(m));
}

void RobotLocalizer::add_candidates(const vision::OmniCandidatePercepts& p) {
  if (!started_ || !config_.use_candidates || !p.processed || p.capture_time == last_candidates_) return;
  last_candidates_ = p.capture_time;
  const hal::Pose2 at = estimate().pose;
  // Each code's predicted bearing, when the robot is on its printed side.
  std::array<double, 32> predicted{};
  std::array<bool, 32> facing{};
  for (std::size_t k = 0; k < code_count_; ++k) {
    const double dx = at.x_m - codes_[k].center[0], dy = at.y_m - codes_[k].center[1];
    facing[k] = dx * std::cos(codes_[k].facing_rad) + dy * std::sin(codes_[k].facing_rad) > 0.0;
    predicted[k] = hal::wrap_angle(std::atan2(-dy, -dx) - at.theta_rad);
  }
  const auto off = [&](std::size_t i, std::size_t k) {
    return std::abs(hal::wrap_angle(p.candidates[i].bearing_rad - predicted[k]));
  };
  for (std::size_t i = 0; i < p.count && i < p.candidates.size(); ++i) {
    std::size_t match = code_count_;
    int within = 0;
    for (std::size_t k = 0; k < code_count_; ++k) {
      if (!facing[k] || off(i, k) > config_.candidate_gate_rad) continue;
      ++within;
      match = k;
    }
    if (within != 1) continue;  // no code there, or two: ambiguous
    // ... and no other candidate nearer that code's prediction.
    bool nearest = true;
    for (std::size_t j = 0; j < p.count && j < p.candidates.size(); ++j) {
      nearest = nearest && (j == i || off(j, match) >= off(i, match));
    }
    if (!nearest) continue;
    BearingMeasurement m;
    m.stamp = p.capture_time;
    m.landmark_x_m = codes_[match].center[0];
    m.landmark_y_m = codes_[match].center[1];
    m.bearing_rad = p.candidates[i].bearing_rad;
    m.variance_rad2 = config_.candidate_bearing_std_rad * config_.candidate_bearing_std_rad;
    count(counters_.candidates, update(m));
  }
}

}  // namespace touchline::localization
