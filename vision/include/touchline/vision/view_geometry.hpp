#pragma once
// Where a pixel looks, for a camera on a pan/tilt head (or fixed to the body at a tilt):
// the ray through the pixel (hal::unproject, so lens distortion is undone) turned by the
// tilt into the head's frame (x along the head's heading, y left, z up), the way
// mocks::camera_pose lays the camera out (camera x right = -left, camera y down = -up,
// camera z forward). The pan then turns that frame about the vertical through the camera.
// Bearings are left of the robot's heading positive; the floor is z = 0.

#include <array>
#include <cmath>
#include <optional>

#include "touchline/hal/camera_model.hpp"

namespace touchline::vision {

struct HeadRay {
  double forward = 0.0, left = 0.0, up = 0.0;  // not normalised
};

inline HeadRay head_ray(const hal::CameraIntrinsics& k, const hal::Pixel& pixel, double tilt_rad) {
  const auto xy = hal::unproject(k, pixel);
  const double ct = std::cos(tilt_rad), st = std::sin(tilt_rad);
  return {ct + xy[1] * st, -xy[0], st - xy[1] * ct};
}

// The ray's direction in the robot's frame, left of its heading positive.
inline double ray_bearing(const HeadRay& r, double pan_rad) { return std::atan2(r.left, r.forward) + pan_rad; }

// The ray's angle above the horizontal.
inline double ray_elevation(const HeadRay& r) { return std::atan2(r.up, std::hypot(r.forward, r.left)); }

// Where the ray meets the horizontal plane `plane_height_m` above the floor, from a camera
// `camera_height_m` up, as (forward, left) from the camera's foot in the robot's axes (the
// pan applied); nullopt when the ray does not go down to the plane ahead of the camera.
inline std::optional<std::array<double, 2>> plane_point(const HeadRay& r, double pan_rad, double camera_height_m,
                                                        double plane_height_m = 0.0) {
  const double drop = plane_height_m - camera_height_m;
  if (!(r.up < -1e-9) || !(drop < 0.0)) return std::nullopt;
  const double t = drop / r.up;
  const double x = t * r.forward, y = t * r.left;
  if (!(x > 0.0)) return std::nullopt;
  const double c = std::cos(pan_rad), s = std::sin(pan_rad);
  return std::array<double, 2>{c * x - s * y, s * x + c * y};
}

}  // namespace touchline::vision
