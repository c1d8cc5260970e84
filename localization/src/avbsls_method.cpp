#include "touchline/localization/avbsls_method.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "touchline/hal/geometry.hpp"

namespace touchline::localization {

AvbslsMethod::AvbslsMethod(Avbsls avbsls, const field::Field& field, AvbslsMethodConfig config)
    : avbsls_(std::move(avbsls)), config_(config) {
  if (field.poles.size() > poles_.size()) {
    throw std::invalid_argument("avbsls: the field has " + std::to_string(field.poles.size()) +
                                " poles; the percepts carry at most " + std::to_string(poles_.size()));
  }
  pole_count_ = field.poles.size();
  for (std::size_t i = 0; i < pole_count_; ++i) poles_[i] = field.poles[i].position;
}

PoseFix AvbslsMethod::locate(const MethodInputs& in) {
  PoseFix none;
  if (in.percepts == nullptr || in.percepts->outcome != vision::FrameOutcome::processed) return none;
  const vision::Percepts& p = *in.percepts;
  // The nearest complete pole of the frame (AVBSLS 4.2: only a complete landmark is used).
  const vision::PoleSighting* best = nullptr;
  for (std::size_t i = 0; i < p.pole_count && i < p.poles.size(); ++i) {
    const auto& s = p.poles[i];
    if (!s.observation.complete || s.field_index >= pole_count_) continue;
    if (best == nullptr || s.observation.f_h > best->observation.f_h) best = &s;
  }
  if (best == nullptr) return none;  // nothing to locate from: not an attempt
  // The heading at the frame's capture: the compass's sample or the estimate, each moved
  // by the odometry's turn since (a frame reaches this task 50 to 150 ms after its
  // exposure; turning at a corner, the robot's heading moves 10 degrees in that time).
  const auto no_heading = invalid_fix(FixMethod::avbsls, FixStatus::feature_not_measured, p.capture_time, 1);
  std::optional<double> heading;
  double heading_std = 0.0;
  if (in.odometry == nullptr) return no_heading;
  if (config_.heading == AvbslsMethodConfig::Heading::compass) {
    if (in.compass == nullptr) return no_heading;
    heading = heading_moved(*in.odometry, in.compass->heading_rad - config_.compass_offset_rad, in.compass->stamp,
                            p.capture_time);
    heading_std = std::max(std::sqrt(std::max(0.0, in.compass->variance_rad2)), config_.compass_min_std_rad);
  } else {
    if (in.estimate == nullptr) return no_heading;
    heading = heading_moved(*in.odometry, in.estimate->pose.theta_rad, in.estimate_stamp, p.capture_time);
    heading_std = std::sqrt(std::max(0.0, in.estimate->cov(2, 2)));
  }
  if (!heading) return no_heading;
  const auto body_before = in.odometry->heading_at(p.capture_time - vision::kPanRateWindow);
  const auto body_at = in.odometry->heading_at(p.capture_time);
  if (!body_before || !body_at) return no_heading;
  const double body_rate = hal::wrap_angle(*body_at - *body_before) / hal::to_seconds(vision::kPanRateWindow);
  if (std::abs(p.head_pan_rate_rad_s + body_rate) > config_.max_turn_rate_rad_s) return no_heading;
  const auto input = avbsls_input(best->observation, p.head.pan_rad, poles_[best->field_index], *heading, heading_std);
  if (!input) return invalid_fix(FixMethod::avbsls, FixStatus::feature_not_measured, p.capture_time, 1);
  last_ = avbsls_.locate(*input);
  last_pole_ = poles_[best->field_index];
  return last_.pose_fix(p.capture_time);
}

void AvbslsMethod::fuse(RobotLocalizer& localizer, const PoseFix& fix) {
  if (!fix.valid() || !last_.valid) return;
  // D_K is from the pan axis, forward_m ahead of the centre: the pole at (f + r cos a,
  // r sin a) in the robot's frame, a = alpha' (eq 17's geometry).
  const double f = avbsls_.camera().forward_m, r = last_.distance_cm / 100.0, a = last_.bearing_rad;
  const double x = f + r * std::cos(a), y = r * std::sin(a);
  const double range = std::hypot(x, y);
  const double drange_dr = (x * std::cos(a) + y * std::sin(a)) / range;
  constexpr double kUninformativeBearingStd = 10.0;
  localizer.add_range_bearing(fix.stamp, last_pole_, range, std::abs(drange_dr) * last_.distance_std_m,
                              std::atan2(y, x), kUninformativeBearingStd);
}

}  // namespace touchline::localization
