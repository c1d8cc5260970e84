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

}  // namespace touchline::vision
