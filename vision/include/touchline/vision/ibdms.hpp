#pragma once
// The AVBSLS camera's intrinsic parameters from an object of known size at known
// distances (paper 000, sec. 3.5.1, eqs 3-7, averaged by eqs 21-23), and the distance
// from the object's size in the image (eqs 8-11).
//
// An object D_S cm across that spans F pixels of a frame F_max pixels wide means the
// frame covers D_max = F_max / F * D_S cm at that distance (eqs 8, 9). The camera's
// optical centre sits D_OP behind the point distances are measured from, so
//   D_max = 2 (D_K + D_OP) tan(theta / 2)
// and distances follow from (eqs 10, 11)  D_K = D_max cot(theta / 2) / 2 - D_OP.
//
// Equations 3-7 did not survive the paper's extraction; rebuilt from that geometry: two
// known distances D_A < D_B with widths D_1, D_2 give
//   tan(theta / 2) = (D_2 - D_1) / (2 (D_B - D_A))                      (3), (4)
//   D_OP = D_1 cot(theta / 2) / 2 - D_A                                  (5), (6)
//   D_OP = (D_OP(H) + D_OP(V)) / 2                                       (7)
// With N distances, each consecutive pair gives one estimate and eqs 21-23 average the
// N - 1 of them: cot(theta_H / 2), cot(theta_V / 2) and D_OP. (Eq. 22 reads "tan
// theta_V / 2 = 2.29" in the text; with the paper's Table 5, a slope of about 0.9 cm of
// view per cm of distance, that value is the cotangent, as in eq. 21, so cot it is here.)

#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace touchline::vision {

struct IbdmsSample {
  double distance_cm = 0.0;  // D_K, known
  double length_px = 0.0;    // F_H or F_V of the object there
};

struct IbdmsAxis {
  double cot_half_angle = 0.0;  // cot(theta / 2), eq 21 or 22
  double angle_rad = 0.0;       // theta
  double d_op_cm = 0.0;         // this axis's D_OP, averaged (eq 5 or 6, then 23)
  int pairs = 0;                // N - 1
  double frame_px = 0.0;        // F_max
  double object_cm = 0.0;       // D_S

  // D_K from the object's length in pixels, eqs 8-11, with the given D_OP (this axis's
  // own, or eq 7's mean of both axes).
  double distance_cm(double length_px, double d_op) const;
};

// One axis from two or more samples (sorted here by distance). frame_px is F_max (320 for
// the horizontal axis of a 320x240 frame), object_cm the object's size along it (D_SH =
// 20 cm across a kid-size pole, D_SV = 60 cm up it). Throws std::invalid_argument for
// fewer than two samples, two at the same distance, a length not positive, or widths
// that do not grow with distance (no camera sees that).
IbdmsAxis ibdms_axis(std::span<const IbdmsSample> samples, double frame_px, double object_cm);

// Beyond the paper: the same model fitted to all samples at once, a least-squares line
// D_max = 2 tan(theta / 2) D_K + 2 tan(theta / 2) D_OP. Eqs 21-23 average the cotangents of
// consecutive pairs, each from two lengths a pixel's quantisation apart; a pair's slope is
// then far noisier than the line through all of them, and the mean of the cotangents is
// biased by that noise (the test measures it on rendered frames: theta_V 2.7 degrees off
// by the pairs, 0.9 by the fit). Same errors thrown.
IbdmsAxis ibdms_axis_fit(std::span<const IbdmsSample> samples, double frame_px, double object_cm);

// Measurements read from a CSV file: a header line `distance_cm,f_h,f_v`, then one line per
// known distance; either length may be left empty (F_H is measured near, F_V further
// away); # starts a comment. Throws std::runtime_error naming the file, the line and what
// was expected.
struct IbdmsSamples {
  std::vector<IbdmsSample> horizontal;
  std::vector<IbdmsSample> vertical;
};
IbdmsSamples read_ibdms_samples(const std::filesystem::path& path);

}  // namespace touchline::vision
