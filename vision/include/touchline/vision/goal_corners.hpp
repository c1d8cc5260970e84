#pragma once
// The goal's corner features (Ball Blaster 4.5): where a goal's post meets the wall and
// the floor, left and right. When enough pixels of the goal's colour are in view, search
// from their mean along its row outwards until a wall pixel: the corner's u is the mean of
// the last goal pixel's and the first wall pixel's. From that wall pixel, search down
// until a grass pixel: the corner's v is the mean of the last wall pixel's and the first
// grass pixel's. A corner above the horizon is discarded (it lies on the floor: the
// report's angle rule of 4.4.2). So is one where the goal and the wall, or the wall and
// the grass, do not meet: more than `max_gap_px` pixels of something else between them
// is a robot standing in front of the post, and the edges found would be its outline.
//
// The searches read the class image and classify, through the table, any pixel sampling
// left unknown, so they work on a sampled image. A class run must last `run` pixels to
// count, so a speck of noise does not end a search. Allocates nothing.

#include "touchline/vision/adaptive_sampling.hpp"
#include "touchline/vision/class_image.hpp"
#include "touchline/vision/colour_table.hpp"
#include "touchline/vision/yuyv.hpp"

namespace touchline::vision {

struct GoalCornerConfig {
  ColourClass goal = kUnknown;
  ColourClass wall = kUnknown;
  ColourClass grass = kUnknown;
  int min_goal_pixels = 60;
  int run = 2;
  int max_gap_px = 10;  // between the goal and the wall, the wall and the grass: an edge's blur, a head that sweeps
};

struct GoalCorner {
  bool found = false;
  bool occluded = false;  // the goal, wall and grass did not meet there: something stands before it
  double u = 0.0, v = 0.0;
};

struct GoalCorners {
  int goal_pixels = 0;
  double mid_u = 0.0, mid_v = 0.0;
  GoalCorner left, right;
};

GoalCorners find_goal_corners(const ClassImage& img, const ColourTable& table, const YuyvView& frame,
                              const GoalCornerConfig& config, double horizon_row);
// The same on a sampled image: the goal's pixels are counted in the blocks sampled whole
// only (where every pixel of interest lies), the same answer for a fraction of the reads.
GoalCorners find_goal_corners(const ClassImage& img, const ColourTable& table, const YuyvView& frame,
                              const GoalCornerConfig& config, double horizon_row, const SampledBlocks& where);

}  // namespace touchline::vision
