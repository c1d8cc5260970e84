#pragma once
// The omnidirectional camera's ground distance of a pixel radius, from its mirror model
// (hal::OmniIntrinsics, unified or traced) and the height h of its effective viewpoint
// above the floor. A pixel at radius r from the image centre sees along a ray at angle
// theta(r) from the downward axis (the mirror is axially symmetric, so the azimuth carries
// over unchanged), and that ray meets the floor at
//
//   d = h tan(theta(r))
//
// from the point below the viewpoint. The ERSOW paper (001, eq. 3) maps r to d by a straight
// line instead; its conclusion asks for a better fit, and this is the function such a fit
// approximates (vision/radial_distance_fit.hpp fits this model's h, and empirical forms, to
// measurements).
//
// theta(r) increases over the mirror's ring. Beyond the radius where it reaches 90 degrees
// (the horizon) the ray does not meet the floor; on a mirror whose rim shows less than the
// horizon every ring pixel does. floor_limit_radius_px() reports the smaller of the two, and
// lookups at or past it, or inside the ring's inner edge (the camera's own reflection),
// return nullopt, never an infinite or NaN distance.
//
// Both directions are tables built at construction, at an even step in r (theta per radius)
// and at an even step in theta (radius per angle; a distance is first turned into its angle,
// atan(d / h), which is bounded where d is not), so every lookup is O(1) and allocates
// nothing: fit for the control loop.

#include <array>
#include <optional>
#include <vector>

#include "touchline/hal/camera_model.hpp"

namespace touchline::vision {

class OmniGroundModel {
 public:
  static constexpr double kDefaultStepPx = 0.25;  // as the traced mirror's own table

  // Throws std::invalid_argument for a height that is not positive and finite, an empty
  // ring, a step that is not positive, a mirror whose inner edge already looks at or above
  // the horizon, or angles that do not increase with the radius (the error names the
  // radius).
  OmniGroundModel(const hal::OmniIntrinsics& intrinsics, double viewpoint_height_m,
                  double step_px = kDefaultStepPx);

  double viewpoint_height_m() const { return height_m_; }
  double inner_radius_px() const { return inner_px_; }
  // The radius from which on the ray does not meet the floor: the horizon's radius, or the
  // mirror's rim where the rim looks below the horizon (horizon_in_ring() tells which).
  double floor_limit_radius_px() const { return limit_px_; }
  bool horizon_in_ring() const { return horizon_in_ring_; }
  // The floor seen at the ring's inner edge; the far end has no bound when the horizon is
  // in the ring.
  double min_distance_m() const;

  // theta(r), radians from the downward axis; nullopt outside [inner, limit).
  std::optional<double> ray_angle_rad(double radius_px) const;
  // d(r), metres along the floor from the point below the viewpoint.
  std::optional<double> distance_m(double radius_px) const;
  // The inverse: the radius at which the floor `distance_m` away is seen; nullopt nearer
  // than min_distance_m() or where the ring ends.
  std::optional<double> radius_px(double distance_m) const;
  // Where a pixel's ray meets the floor, in the camera frame's x and y (metres; x the
  // image's right, y its down), relative to the point below the viewpoint.
  std::optional<std::array<double, 2>> floor_point(const hal::Pixel& pixel) const;

 private:
  double cx_ = 0.0, cy_ = 0.0;
  double height_m_ = 0.0;
  double inner_px_ = 0.0;
  double limit_px_ = 0.0;
  bool horizon_in_ring_ = false;
  double step_px_ = 0.0;             // of angle_by_radius_, from inner_px_
  double angle_step_ = 0.0;          // of radius_by_angle_, from angle_by_radius_.front()
  std::vector<double> angle_by_radius_;
  std::vector<double> radius_by_angle_;
};

}  // namespace touchline::vision
