#pragma once
// ERSOW self-location (paper 001, "Position Data Estimation System Based on Recognized Field
// Landmark Using Deep Neural Network for ERSOW Soccer Robot"): an omnidirectional camera sees
// two recognised L-shaped line corners of the field, and their pixels give the robot's pose.
//
// The chain, with the paper's equation numbers (the derivations are in ersow.cpp):
//   eq. 1        the corner's pixel radius r from the mirror centre;
//   eq. 2        its bearing from the image's axis;
//   eq. 3        r to the floor distance d: the paper's straight line d = A + B r, or a better
//                fit (its conclusion asks for one): any RadialRange below;
//   eqs. 4-10    the orientation from the midpoint C of the two corners;
//   eqs. 11-15   the position by Heron's formula on the triangle (corner A, corner B, robot).
//
// The image frame is the project's omnidirectional one (mocks::omni_camera_pose,
// vision::OmniFloorView): u to the image's right is the robot's left (a mirror reverses), v
// down the image is the robot's back; the mirror's axis is the robot's centre.
//
// The covariance is propagated from the pixel noise through the whole chain (the distance
// model's slope, the bearings, Heron's formula and the orientation) by its Jacobian. The fix
// does not allocate.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "touchline/field/field.hpp"
#include "touchline/hal/time.hpp"
#include "touchline/localization/pose_fix.hpp"

namespace touchline::vision {
class OmniGroundModel;
class RadialCurve;
}  // namespace touchline::vision

namespace touchline::localization {

// The omni camera's pixel radius (from the mirror centre) to floor distance (from the point
// below the viewpoint), as the ERSOW fix takes it: an interface, so that the paper's line and
// a better fit can be compared on the same sightings. distance_m() must not allocate;
// nullopt where the model has no value (outside its calibrated span, inside the mirror's
// inner ring, beyond the horizon).
class RadialRange {
 public:
  virtual ~RadialRange() = default;
  virtual std::optional<double> distance_m(double radius_px) const = 0;
};

// Eq. 3 with the paper's own coefficients (in metres): d = a + b r, answered for radii in
// [min_radius_px, max_radius_px] where d is positive.
class LinearRadialRange final : public RadialRange {
 public:
  LinearRadialRange(double a_m, double b_m_per_px, double min_radius_px = 0.0,
                    double max_radius_px = 1e9);
  std::optional<double> distance_m(double radius_px) const override;
  // The inverse, for making exact test pixels: nullopt where distance_m would not answer.
  std::optional<double> radius_px(double d_m) const;

 private:
  double a_m_, b_m_per_px_, min_px_, max_px_;
};

// A fitted curve of vision::RadialDistanceFit (its linear form is eq. 3 fitted; the others
// are the better fits). Keeps a reference: the curve must outlive it.
class CurveRadialRange final : public RadialRange {
 public:
  explicit CurveRadialRange(const vision::RadialCurve& curve) : curve_(&curve) {}
  std::optional<double> distance_m(double radius_px) const override;

 private:
  const vision::RadialCurve* curve_;
};

// The mirror model itself, d = h tan(theta(r)) (vision::OmniGroundModel). Keeps a reference.
class MirrorRadialRange final : public RadialRange {
 public:
  explicit MirrorRadialRange(const vision::OmniGroundModel& model) : model_(&model) {}
  std::optional<double> distance_m(double radius_px) const override;

 private:
  const vision::OmniGroundModel* model_;
};

// One recognised L corner: where it is in the image and which field corner it is.
struct LCornerSighting {
  double u_px = 0.0;   // right of the mirror centre in the image (the robot's left)
  double v_px = 0.0;   // below the mirror centre (the robot's back)
  double std_px = 0.0; // standard deviation of each of u and v (isotropic, independent)
  std::uint16_t corner_index = 0;                    // into the field's corners
  Eigen::Vector2d corner = Eigen::Vector2d::Zero();  // its position, field frame (m)
};

// The sighting of the field's corner `index` at pixel (u, v); nullopt when there is no such
// corner or it is not an L corner (kind "L").
std::optional<LCornerSighting> l_corner_sighting(const field::Field& field, std::size_t index, double u_px,
                                                 double v_px, double std_px);

struct ErsowConfig {
  // Two corners nearer than this give no usable triangle (landmarks_too_close).
  double min_baseline_m = 0.5;
  // The angle the two corners subtend at the robot, from the distances (eq. 4) and from the
  // bearings, must be at least this from 0 and from 180 degrees: at 0 or 180 the robot is on
  // the line through the corners, Heron's height is zero and which side it is on is unknown
  // (degenerate_triangle).
  double min_angle_rad = 0.0872664625997164788;  // 5 degrees
  // The distance model's slope dd/dr by a central difference over +- this (the models are
  // tables or fits: a step of a fraction of a pixel, not a derivative at machine precision).
  double slope_step_px = 0.5;
  // A pixel standard deviation below this counts as this (a zero would make the covariance
  // singular).
  double min_pixel_std_px = 0.01;
  // The linearisation behind the covariance holds while the robot's distance t from the
  // corners' line (Heron's height) is well above its own standard deviation: t is a square
  // root near zero, and the heading goes through the direction from C to the robot. A fix whose
  // propagated standard deviation of t exceeds this share of t is refused (ill_conditioned):
  // a flat triangle for the noise, where the covariance would understate the error.
  double max_relative_height_std = 0.15;
  // The distance model's own error per corner (e.g. its held-out RMSE), added to each
  // distance's variance as independent noise. 0 when the model is exact.
  double range_model_std_m = 0.0;
};

// The paper's intermediate quantities, for tests and diagnostics (angles in radians).
struct ErsowSteps {
  double radius_a_px = 0.0, radius_b_px = 0.0;    // eq. 1
  double bearing_a_rad = 0.0, bearing_b_rad = 0.0;  // eq. 2, robot frame, CCW from the heading
  double distance_a_m = 0.0, distance_b_m = 0.0;  // eq. 3
  double baseline_m = 0.0;                        // |AB|, the paper's 3.0 m line C
  double alpha_rad = 0.0;   // eq. 4: the angle at the robot between the two corners
  double gamma_rad = 0.0;   // eq. 6: the angle at corner A between AB and A-robot
  double h_c_m = 0.0;       // eq. 5: the robot's distance to C
  double theta2_rad = 0.0;  // eq. 7: the angle at C between C-A and C-robot
  double beta2_rad = 0.0;   // eq. 8: 180 degrees less theta2
  double beta_rad = 0.0;    // eq. 9: C's bearing in the robot frame (eq. 10: the heading relative to C)
  double height_m = 0.0;    // eqs. 11-12: t, the robot's distance from the line AB
  double along_m = 0.0;     // eq. 13: p, signed, from A towards B to the foot of that height
  int side = 0;             // +1: the robot is left of A->B; -1: right (from the bearings)
};

// The robot's pose from two L-corner sightings through `range`, with its covariance.
// Refused: a value or standard deviation not finite or negative (bad_measurement); the same
// corner twice (same_landmark_twice); corners nearer than min_baseline_m
// (landmarks_too_close); a radius the model does not answer (outside_range_model); distances
// that make no triangle with the baseline, or the robot within min_angle_rad of the corners'
// line (degenerate_triangle); a covariance that is not one, or a triangle too flat for the
// noise (max_relative_height_std; ill_conditioned).
PoseFix ersow_fix(const LCornerSighting& a, const LCornerSighting& b, const RadialRange& range, hal::Timestamp stamp,
                  const ErsowConfig& config = {}, ErsowSteps* steps = nullptr);

}  // namespace touchline::localization
