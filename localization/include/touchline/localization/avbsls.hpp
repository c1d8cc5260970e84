#pragma once
// AVBSLS (paper 000, Hsia et al.): the robot's pose from one complete landmark pole seen by
// a camera on a pan head, the robot's heading being known.
//
//  1. Distance mode (sec. 3.3, 4.3): a first estimate of the photo-distance D_K from the
//     uncalibrated F_H picks the mode: near (D_K <= 190 cm) measures D_K from F_H; beyond
//     it, mid measures it from F_V, and a mid distance past 400 cm is the far mode: no fix.
//  2. Calibration to the frame's centre (sec. 3.4, 4.4, eqs 18, 19): F_H and F_V depend on
//     where the pole is in the frame (X_C); they are brought to their centre value by
//     F' = F * scale(X_C) - subtract(X_C, F), both tables read from a file.
//  3. Distance by IBDMS (eqs 8-11, vision::IbdmsAxis) from the calibrated length, refined
//     by the mode's BPN when one is set (sec. 3.6, avbsls_bpn.hpp).
//  4. Pan-angle correction (sec. 3.7, eq 20, Table 1): the landmark's direction is the pan
//     angle alpha plus the landmark's angle off the optical axis, looked up by X_C: alpha'.
//  5. Pose by eq 17 from the landmark's known position, D_K and alpha' (see avbsls.cpp for
//     the reconstruction of the equation), with a covariance from the pixel noise of the
//     length and of X_C, the pan angle's noise and the heading's, by Jacobian propagation.
//
// The paper's own accuracy measure (sec. 4.1, 5.2, Table 7) is the share of fixes in the
// right 30 cm block of the 29 x 17 grid: grid_block_accuracy.
//
// Signs: bearings and pan angles are left of the heading positive (hal, vision). The
// paper's alpha and the table's offsets are right positive (eq 20 subtracts for a pole on
// the left of the frame); the file keeps the paper's sign, converted here.

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "touchline/field/field.hpp"
#include "touchline/localization/avbsls_bpn.hpp"
#include "touchline/localization/pose_estimate.hpp"
#include "touchline/localization/pose_fix.hpp"
#include "touchline/vision/ibdms.hpp"
#include "touchline/vision/pole_detector.hpp"

namespace touchline::localization {

// A table of one variable: `step` holds band edges x[0] < ... < x[n] and n values (value i
// from x[i] up to, not including, x[i + 1]; the first and last band extend outwards);
// `linear` holds n points, interpolated, flat beyond the ends.
struct LookupTable1D {
  enum class Kind { step, linear };
  Kind kind = Kind::linear;
  std::vector<double> x;
  std::vector<double> value;

  double at(double x) const;
  double slope(double x) const;  // d value / d x; 0 for a step table
  // Sizes that fit the kind, edges or points strictly increasing, everything finite.
  bool consistent() const;
  static LookupTable1D constant(double v) { return {Kind::linear, {0.0}, {v}}; }
};

// One rule of eq 18 or 19: when lo <= X_C < hi (any of the ranges) and f_lo <= F < f_hi,
// subtract `subtract` pixels.
struct SizeRule {
  std::vector<std::array<double, 2>> x_c;  // [lo, hi) ranges, any of which matches
  double f_lo = 0.0;
  double f_hi = 0.0;
  double subtract = 0.0;
};

// F' = F * scale(X_C) - subtract of the first rule that matches (0 when none does).
struct SizeCalibration {
  LookupTable1D scale = LookupTable1D::constant(1.0);
  std::vector<SizeRule> rules;

  double apply(double f_px, double x_c_px) const;
  double d_df(double x_c_px) const { return scale.at(x_c_px); }
  double d_dxc(double f_px, double x_c_px) const { return f_px * scale.slope(x_c_px); }
};

struct AvbslsTables {
  double near_max_cm = 190.0;  // sec. 4.3
  double mid_max_cm = 400.0;
  LookupTable1D pan_offset_deg;  // eq 20 / Table 1: X_C -> the pole's angle right of the optical axis
  // The table's own 1-sigma error, added to the pan angle's noise: a step table of 5 degree
  // bands (eq 20) is up to 2.5 degrees off inside a band, 5 / sqrt(12) = 1.44 degrees sigma.
  double pan_offset_std_deg = 0.0;
  SizeCalibration f_h;           // eq 18
  SizeCalibration f_v;           // eq 19
};

// Reads the tables (localization/data/avbsls-paper.toml is the paper's; the format is
// documented there). Throws std::runtime_error "file:line: what: expected ..., found ...".
AvbslsTables load_avbsls_tables(const std::filesystem::path& path);

enum class AvbslsMode { near, mid, far };
const char* to_string(AvbslsMode m);

// The camera: IBDMS axes (vision::ibdms_axis from `touchline calibrate ibdms`, or built
// from a pinhole model) and where the pan axis sits on the robot. Each axis measures with
// its own D_OP (eqs 5, 6); for the paper's eq 7, put the mean of the two in both.
struct AvbslsCamera {
  vision::IbdmsAxis horizontal;  // F_H: D_S = the pole's diameter
  vision::IbdmsAxis vertical;    // F_V: D_S = the pole's height
  double forward_m = 0.0;        // the camera (pan axis) ahead of the robot's centre
};

// The camera's IBDMS axes from a calibration file's [ibdms] table, as `touchline calibrate
// ibdms --out` and `touchline calibrate avbsls` write it: frame = [F_max(H), F_max(V)],
// width_cm and height_cm (D_SH, D_SV), and either the paper's averages of consecutive pairs
// (eqs 21-23: cot_half_theta_h, cot_half_theta_v and eq 7's common d_op_cm) or, with
// `least_squares`, the lines fitted through all samples (fit_cot_half_theta_h,
// fit_d_op_h_cm, and the same for v), each axis with its own D_OP. Throws
// std::runtime_error "file:line: what: expected ..., found ...".
enum class IbdmsLines { pair_averages, least_squares };
AvbslsCamera load_avbsls_camera(const std::filesystem::path& path, IbdmsLines lines, double forward_m);

// 1-sigma noise of the inputs, for the covariance.
struct AvbslsNoise {
  double length_px = 0.5;  // F_H or F_V
  double x_c_px = 0.5;
  double pan_rad = 0.005;
};

struct AvbslsInput {
  double f_h_px = 0.0;
  double f_v_px = 0.0;
  bool f_v_measured = true;  // false when the frame cut the pole (near mode only)
  double x_c_px = 0.0;
  double pan_rad = 0.0;        // alpha, left positive
  field::Point2 landmark{};    // the pole's position on the field, m
  double heading_rad = 0.0;    // the robot's heading, known (compass or filter)
  double heading_std_rad = 0.0;
};

// The input from a pole detector's observation: F_H, F_V (when the frame did not cut the
// pole), and X_C: the centre of the five points, or the middle of the box when only F_H was
// measured. nullopt when F_H was not measured (no pole, or within the 32-pixel side margin
// of sec. 4.2: incomplete).
std::optional<AvbslsInput> avbsls_input(const vision::PoleObservation& pole, double pan_rad, field::Point2 landmark,
                                        double heading_rad, double heading_std_rad);

struct AvbslsFix {
  bool valid = false;
  AvbslsMode mode = AvbslsMode::far;
  const char* reason = "";         // why there is no fix, when !valid
  FixStatus status = FixStatus::no_measurement;  // the same, as every method says it
  double first_estimate_cm = 0.0;  // D_K from the uncalibrated F_H, which picks the mode
  double distance_cm = 0.0;        // D_K, calibrated
  double bearing_rad = 0.0;        // alpha' (left positive), the pole from the heading
  double distance_std_m = 0.0;     // D_K's standard deviation, from the length's and X_C's noise
  PoseEstimate estimate;           // the robot's pose and covariance (x, y in m, theta)

  // As every method's fix, for the fusing filter: captured at `stamp`, one landmark.
  PoseFix pose_fix(hal::Timestamp stamp) const;
};

class Avbsls {
 public:
  // Throws std::invalid_argument for an axis that is not calibrated, noise not positive,
  // or a table that is not consistent (LookupTable1D::consistent).
  Avbsls(AvbslsTables tables, AvbslsCamera camera, AvbslsNoise noise);
  // Does not allocate.
  AvbslsFix locate(const AvbslsInput& in) const;
  const AvbslsTables& tables() const { return tables_; }
  const AvbslsCamera& camera() const { return camera_; }
  // The improved IBDMS (sec. 3.6): each mode's distance refined by its network, when given.
  void set_refinement(AvbslsBpns bpns) { bpns_ = std::move(bpns); }

 private:
  AvbslsTables tables_;
  AvbslsBpns bpns_;
  AvbslsCamera camera_;
  AvbslsNoise noise_;
};

// The paper's accuracy: the share of (estimate, truth) pairs whose positions fall in the same
// block of the field's grid (field::grid_block). A pair with either point off the grid counts
// as wrong. Throws std::invalid_argument for a field without a grid or spans of different
// lengths; an empty span gives 0.
double grid_block_accuracy(const field::Field& field, std::span<const hal::Pose2> estimates,
                           std::span<const hal::Pose2> truths);

}  // namespace touchline::localization
