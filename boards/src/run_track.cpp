#include "touchline/boards/run_track.hpp"

#include <algorithm>
#include <cmath>

namespace touchline::boards {

TrackRecorder::TrackRecorder(std::span<const std::string> methods, bool has_truth, double interval_s,
                             std::int64_t base_period_us, double duration_s)
    : has_truth_(has_truth) {
  const double period_s = static_cast<double>(base_period_us) * 1e-6;
  decimation_ = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(interval_s / period_s)));
  track_.interval_s = static_cast<double>(decimation_) * period_s;
  // Tick 0 and the last tick both sample: one more than the intervals.
  const auto samples = static_cast<std::size_t>(std::ceil(duration_s / track_.interval_s)) + 2;
  track_.t_s.reserve(samples);
  if (has_truth_) track_.truth.reserve(samples);
  for (const auto& name : methods) {
    track_.methods.push_back({name, {}});
    track_.methods.back().poses.reserve(samples);
  }
  track_.sightings.reserve(samples * kSightingsPerSample);
}

void TrackRecorder::add_sample(double t_s, const hal::Pose2& truth,
                               std::span<const localization::PoseEstimate> estimates) {
  if (track_.t_s.size() == track_.t_s.capacity()) {
    ++track_.samples_dropped;
    return;
  }
  track_.t_s.push_back(t_s);
  if (has_truth_) track_.truth.push_back(truth);
  for (std::size_t i = 0; i < track_.methods.size(); ++i) {
    track_.methods[i].poses.push_back(i < estimates.size() ? estimates[i] : localization::PoseEstimate{});
  }
}

void TrackRecorder::add_sighting(const LandmarkSighting& s) {
  if (track_.sightings.size() == track_.sightings.capacity()) {
    ++track_.sightings_dropped;
    return;
  }
  track_.sightings.push_back(s);
}

void TrackRecorder::add_percepts(const vision::Percepts& p, double t_s, const hal::Pose2& from,
                                 const field::Field& field) {
  if (p.outcome != vision::FrameOutcome::processed || t_s - last_frame_t_s_ < track_.interval_s * 0.999) return;
  if (p.goal_count == 0 && p.pole_count == 0 && p.beacon_count == 0) return;
  last_frame_t_s_ = t_s;
  const double c = std::cos(from.theta_rad), s = std::sin(from.theta_rad);
  // A floor point at (bearing, distance) from the robot's centre, in the field.
  const auto located = [&](const vision::FloorPointSighting& f) {
    const double x = f.distance_m * std::cos(f.bearing_rad), y = f.distance_m * std::sin(f.bearing_rad);
    return field::Point2{from.x_m + c * x - s * y, from.y_m + s * x + c * y};
  };
  for (std::size_t g = 0; g < p.goal_count; ++g) {
    const auto& goal = p.goals[g];
    if (goal.field_index >= field.goals.size()) continue;
    const vision::FloorPointSighting* posts[2] = {&goal.left, &goal.right};
    for (std::uint8_t post = 0; post < 2; ++post) {
      const auto& f = *posts[post];
      if (!f.seen) continue;
      LandmarkSighting out{t_s, from, field::LandmarkKind::goal, goal.field_index, post, f.on_floor, {}};
      if (f.on_floor) out.at = located(f);
      add_sighting(out);
    }
  }
  for (std::size_t i = 0; i < p.pole_count; ++i) {
    const auto& pole = p.poles[i];
    if (pole.field_index >= field.poles.size()) continue;
    add_sighting({t_s, from, field::LandmarkKind::pole, pole.field_index, 0, false, {}});
  }
  for (std::size_t i = 0; i < p.beacon_count; ++i) {
    const double seen = from.theta_rad + p.beacons[i].bearing_rad;
    std::size_t best = field.beacons.size();
    double best_off = hal::deg_to_rad(10.0);
    for (std::size_t b = 0; b < field.beacons.size(); ++b) {
      const auto& at = field.beacons[b].position;
      const double off = std::abs(hal::wrap_angle(std::atan2(at[1] - from.y_m, at[0] - from.x_m) - seen));
      if (off < best_off) {
        best_off = off;
        best = b;
      }
    }
    if (best == field.beacons.size()) continue;
    add_sighting({t_s, from, field::LandmarkKind::beacon, static_cast<std::uint16_t>(best), 0, false, {}});
  }
}

}  // namespace touchline::boards
