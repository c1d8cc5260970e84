#pragma once
// From vision to the Ball Blaster EKF: the goal corners a frame's percepts hold
// (vision::FramePipeline, Ball Blaster 4.5: each goal's left and right corner pixel, and the
// head's angles at the frame's capture time) as CornerObservations, by the triangulation of
// section 5.2.1 (ballblaster_ekf.hpp). The pipeline knows which field goal it saw; the goal's
// colour comes from the field model, and the corner's side from the image (its left corner
// is the left one, facing the goal), so every observation carries both.
//
// Set-up (corner_vision) may allocate and throws on a configuration that cannot work;
// corner_observations allocates nothing and never throws.

#include <array>
#include <cstddef>
#include <optional>
#include <span>

#include "touchline/field/field.hpp"
#include "touchline/localization/ballblaster_ekf.hpp"
#include "touchline/vision/frame_pipeline.hpp"

namespace touchline::localization {

struct CornerVision {
  static constexpr std::size_t kMaxFieldGoals = 8;
  BallBlasterCamera camera;     // the pipeline's lens, height and mount offset
  double pixel_std_px = 2.0;    // the corner extractor's error, as an isotropic std
  double height_std_m = 0.002;  // of h
  // By field::Field::goals index: the goal's colour, nullopt for a goal that is not the
  // yellow or the blue one (its corners are not the report's features).
  std::array<std::optional<GoalColour>, kMaxFieldGoals> colour_of_goal{};
};

// Throws std::invalid_argument when the field lacks a yellow or blue goal (goal_corners'
// reason), has more than kMaxFieldGoals goals, a pipeline goal's index is not one of the
// field's, or a noise is negative or not finite.
CornerVision corner_vision(const field::Field& field, const vision::FramePipelineConfig& pipeline, double pixel_std_px,
                           double height_std_m);

// The observations of one frame into `out`, stamped with its capture time; returns how many
// (at most out.size()). A corner not found, or on a ray that does not reach the floor, is
// skipped, and so is every corner of a goal that is not the yellow or the blue one.
std::size_t corner_observations(const CornerVision& vision, const vision::Percepts& percepts,
                                std::span<CornerObservation> out);

}  // namespace touchline::localization
