#pragma once
// A pose fix: what one localization method makes of one set of measurements. Every
// method (SAURO, SanBot, and the others of issue #9) returns one; the fusing filter
// takes it as a measurement at its capture time.
//
// Fixed-size and trivially copyable, so it can travel on an executive channel. An
// invalid fix keeps its reason and carries no pose: a filter must check valid() first.

#include <Eigen/Core>
#include <cstdint>
#include <string_view>
#include <type_traits>

#include "touchline/hal/time.hpp"
#include "touchline/localization/pose_estimate.hpp"

namespace touchline::localization {

enum class FixMethod : std::uint8_t {
  none,
  sauro_two_landmarks,    // paper 002, sec. 2: heading plus two visual angles
  sauro_three_landmarks,  // paper 002, sec. 3: three pairwise fixes, the ellipse around them
  sauro_least_squares,    // beyond paper 002: every bearing and the compass, Gauss-Newton
  sanbot,                 // paper 003, sec. 4.4: one coded landmark with its own pose
  ersow,                  // paper 001, sec. II.D-E: two L corners in the omni image, eqs 1-15
  avbsls,                 // paper 000, sec. 3: one landmark pole's distance and bearing, eq 17
  landmark_pair,          // two known landmarks with range and bearing (a goal's two corners)
};

enum class FixStatus : std::uint8_t {
  ok,
  no_measurement,         // nothing was computed
  too_few_landmarks,
  bad_measurement,        // a value or a standard deviation not finite, a range not positive
  parallel_bearings,      // the sight lines (nearly) coincide: landmarks collinear with the robot
  landmark_behind,        // the solution puts a landmark behind its own bearing
  not_converged,
  code_seen_from_behind,  // a coded landmark's sighting puts the camera behind its printed side
  ill_conditioned,        // the solution's covariance cannot be computed reliably
  same_landmark_twice,    // two measurements name the same landmark
  landmarks_too_close,    // the landmarks are too near each other for a usable geometry
  degenerate_triangle,    // the distances make no triangle, or the robot is on the landmarks' line
  outside_range_model,    // the distance model has no value at the measured pixel radius
  feature_not_measured,   // the method needs a feature the frame did not give (cut by its edge)
  unknown_landmark,       // a coded landmark's payload names no landmark of this field, or another pose
};

std::string_view name(FixMethod method);
// What an invalid status means, in a sentence (a string literal: no allocation).
std::string_view describe(FixStatus status);

struct PoseFix {
  PoseEstimate estimate;  // pose and its covariance; zeros when not valid
  FixMethod method = FixMethod::none;
  FixStatus status = FixStatus::no_measurement;
  std::uint8_t landmarks = 0;  // how many landmarks the fix used
  hal::Timestamp stamp;        // capture time of the measurements

  bool valid() const { return status == FixStatus::ok; }
};
static_assert(std::is_trivially_copyable_v<PoseFix>);

// A fix that failed for `status`, with no pose.
inline PoseFix invalid_fix(FixMethod method, FixStatus status, hal::Timestamp stamp, std::size_t landmarks = 0) {
  PoseFix f;
  f.method = method;
  f.status = status;
  f.stamp = stamp;
  f.landmarks = static_cast<std::uint8_t>(landmarks > 255 ? 255 : landmarks);
  return f;
}

// The covariance of an estimate as a matrix, and back (symmetrised).
Eigen::Matrix3d covariance_matrix(const PoseEstimate& e);
void set_covariance(PoseEstimate& e, const Eigen::Matrix3d& cov);

// Normalised estimation error squared of an estimate against the truth, the heading error
// wrapped: e^T P^-1 e over (x, y, theta) (3 dof), or over (x, y) alone (2 dof). NaN when
// the covariance is singular.
double pose_nees(const PoseEstimate& e, const hal::Pose2& truth);
double position_nees(const PoseEstimate& e, const hal::Pose2& truth);

}  // namespace touchline::localization
