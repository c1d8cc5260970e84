#include "touchline/localization/ballblaster_vision.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace touchline::localization {

CornerVision corner_vision(const field::Field& field, const vision::FramePipelineConfig& pipeline, double pixel_std_px,
                           double height_std_m) {
  if (!(pixel_std_px >= 0.0) || !std::isfinite(pixel_std_px) || !(height_std_m >= 0.0) ||
      !std::isfinite(height_std_m)) {
    throw std::invalid_argument("ballblaster vision: the pixel and height noise must be finite and non-negative");
  }
  if (field.goals.size() > CornerVision::kMaxFieldGoals) {
    throw std::invalid_argument("ballblaster vision: field '" + field.name + "' has " +
                                std::to_string(field.goals.size()) + " goals, at most " +
                                std::to_string(CornerVision::kMaxFieldGoals) + " are supported");
  }
  for (const auto& g : pipeline.goals) {
    if (g.field_index >= field.goals.size()) {
      throw std::invalid_argument("ballblaster vision: the pipeline's goal " + std::to_string(g.field_index) +
                                  " is not one of field '" + field.name + "''s " + std::to_string(field.goals.size()) +
                                  " goals");
    }
  }
  CornerVision v;
  v.camera.intrinsics = pipeline.camera;
  v.camera.height_m = pipeline.camera_height_m;
  v.camera.forward_m = pipeline.camera_forward_m;
  v.pixel_std_px = pixel_std_px;
  v.height_std_m = height_std_m;
  const auto index = goal_indices(field);
  v.colour_of_goal[index[0]] = GoalColour::yellow;
  v.colour_of_goal[index[1]] = GoalColour::blue;
  return v;
}

std::size_t corner_observations(const CornerVision& v, const vision::Percepts& p, std::span<CornerObservation> out) {
  std::size_t n = 0;
  const std::size_t goals = std::min<std::size_t>(p.goal_count, p.goals.size());
  for (std::size_t i = 0; i < goals; ++i) {
    const vision::GoalSighting& g = p.goals[i];
    if (g.field_index >= v.colour_of_goal.size() || !v.colour_of_goal[g.field_index]) continue;
    for (const auto& [corner, side] : {std::pair{&g.left, GoalSide::left}, std::pair{&g.right, GoalSide::right}}) {
      if (!corner->seen || !corner->on_floor || n >= out.size()) continue;
      auto o = observe_corner(v.camera, {corner->u, corner->v}, p.head.pan_rad, p.head.tilt_rad, v.pixel_std_px,
                              v.height_std_m, p.capture_time);
      if (!o) continue;
      o->colour = v.colour_of_goal[g.field_index];
      o->side = side;
      out[n++] = *o;
    }
  }
  return n;
}

}  // namespace touchline::localization
