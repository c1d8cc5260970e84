#include "touchline/behaviour/landmark_search.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace touchline::behaviour {

LandmarkSearch::LandmarkSearch(const LandmarkSearchConfig& config) : config_(config) {
  if (!(config.pan_max_rad > config.pan_min_rad) || !(config.step_rad > 0.0) || !(config.hold_s >= 0.0)) {
    throw std::invalid_argument("landmark search: the pan range and the step must be positive, the hold not negative");
  }
  target_rad_ = std::clamp(0.0, config.pan_min_rad, config.pan_max_rad);
}

HeadRequest LandmarkSearch::step(hal::Timestamp now, double head_pan_rad, bool head_moving, const LandmarkView& view) {
  const HeadRequest look{HeadRequest::Mode::look, target_rad_, config_.tilt_rad};
  const bool there = !head_moving && std::abs(head_pan_rad - target_rad_) <= config_.settled_rad;
  if (!there) {
    holding_ = false;
    return look;
  }
  if (!holding_) {
    holding_ = true;
    still_since_ = now;
    saw_still_frame_ = false;
    cut_seen_ = false;
    whole_seen_ = false;
  }
  // Only a frame exposed after the head stopped counts: an earlier one may be smeared.
  if (view.frame != last_frame_) {
    last_frame_ = view.frame;
    if (view.capture_time >= still_since_) {
      saw_still_frame_ = true;
      for (std::size_t i = 0; i < view.count && i < LandmarkView::kMax; ++i) {
        if (view.complete[i]) {
          whole_seen_ = true;
        } else if (!cut_seen_) {
          cut_seen_ = true;
          cut_bearing_rad_ = view.bearing_rad[i];
        }
      }
    }
  }
  if (!saw_still_frame_ || hal::to_seconds(now - still_since_) < config_.hold_s) return look;
  ++counters_.looks;
  counters_.whole_seen += whole_seen_ ? 1 : 0;
  holding_ = false;
  // A landmark cut by the frame's edge, and none whole: centre it and look again.
  if (cut_seen_ && !whole_seen_ && !recentring_) {
    const double centre = std::clamp(cut_bearing_rad_, config_.pan_min_rad, config_.pan_max_rad);
    if (std::abs(centre - target_rad_) > config_.settled_rad) {
      ++counters_.recentred;
      recentring_ = true;
      target_rad_ = centre;
      return {HeadRequest::Mode::look, target_rad_, config_.tilt_rad};
    }
  }
  recentring_ = false;
  // On across the range, turning back at its ends.
  double next = target_rad_ + direction_ * config_.step_rad;
  if (next > config_.pan_max_rad || next < config_.pan_min_rad) {
    direction_ = -direction_;
    next = std::clamp(target_rad_ + direction_ * config_.step_rad, config_.pan_min_rad, config_.pan_max_rad);
  }
  target_rad_ = next;
  return {HeadRequest::Mode::look, target_rad_, config_.tilt_rad};
}

}  // namespace touchline::behaviour
