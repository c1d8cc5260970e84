#pragma once
// Cleaning a class image (Ball Blaster 4.4.1-4.4.2).
//
// The same-class filter, eqs 17-18: a pixel of a class of interest survives when at least
// `min_same` pixels of its 3x3 neighbourhood (itself included, eq 18's |x - a| <= 1,
// |y - b| <= 1) have its class; otherwise it becomes unknown. Every pixel is judged on the
// image as it was before filtering (eq 17 defines the output set from h, the input
// labels). Pixels of other classes are left alone, which saves the work on the large
// patches of grass (the report's reason). Outside the image counts as not the same.
//
// Horizon rejection (4.4.2, first rule): a ball pixel above the horizon is impossible,
// since the camera is higher than the ball is big; the horizon's row comes from the head's
// tilt through the pinhole model.

#include <vector>

#include "touchline/hal/camera_model.hpp"
#include "touchline/vision/adaptive_sampling.hpp"
#include "touchline/vision/class_image.hpp"

namespace touchline::vision {

// `out` must have the size of `in` (else std::invalid_argument); allocates nothing.
// Returns how many pixels were removed.
std::size_t filter_same_class(const ClassImage& in, ClassImage& out, const ClassMask& classes, int min_same);
// The same, judging only the pixels of the sampled blocks (the rest are copied): the same
// answer on a sampled image, whose pixels of interest all lie in those blocks.
std::size_t filter_same_class(const ClassImage& in, ClassImage& out, const ClassMask& classes, int min_same,
                              const SampledBlocks& where);

// The row of the horizon in the image of a camera tilted by `tilt_rad` (up positive) with
// no roll, from the principal point and focal length (lens distortion ignored: the horizon
// is a line only without it). May lie outside the image.
double horizon_row(const hal::CameraIntrinsics& k, double tilt_rad);

// Sets pixels of `cls` above `horizon_row` (rows v < horizon_row) to unknown; returns how
// many.
std::size_t reject_above_horizon(ClassImage& img, ColourClass cls, double horizon_row);
std::size_t reject_above_horizon(ClassImage& img, ColourClass cls, double horizon_row, const SampledBlocks& where);

// The report's other two rejection rules (4.4.2), in its order, after the 3x3 filter:
//  - grass pixels above a goal in the same column are rejected (no floor above the
//    floor's edge; the Bayer mask's bright green line on a goal's top edge); the goal's
//    top is the first run of `run` goal pixels, so that a goal-coloured speck on the
//    carpet does not clear the grass above it (rule 3 then removes the speck);
//  - goal pixels below the grass line are rejected (the ball's specular highlight taken
//    for the blue goal). The grass line of a column is the first run of `run` grass pixels
//    from the top, so that a speck of green higher up does not move it.
// As the report says, the second rule fails when a goal is right behind the ball against
// a wall; it is for the goals standing on the floor's edge. Set-up allocates a row of
// column marks; apply() allocates nothing.
class FloorRules {
 public:
  FloorRules(int width, ColourClass grass, ClassMask goals, int run = 2);
  struct Removed {
    std::size_t grass = 0, goal = 0;
  };
  Removed apply(ClassImage& img);
  // The same answer on a sampled image, visiting only the columns with goal pixels.
  Removed apply(ClassImage& img, const SampledBlocks& where);

 private:
  void check(const ClassImage& img) const;
  Removed apply_columns(ClassImage& img, int u0, int u1, int v0, int v1);
  ColourClass grass_;
  ClassMask goals_;
  int run_;
  std::vector<int> top_goal_;    // per column: the goal's top row, or -1
  std::vector<int> grass_line_;  // per column: the grass line's row, or the height (first: goal streaks)
};

}  // namespace touchline::vision
