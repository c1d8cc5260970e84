#pragma once
// The pinhole camera with radial distortion, in OpenCV's convention, so a calibration
// from OpenCV (camera matrix and k1, k2) carries over unchanged. Camera frame: x right,
// y down, z forward (along the optical axis), metres.
//
//   x' = X / Z,  y' = Y / Z,  r^2 = x'^2 + y'^2
//   u = fx x' (1 + k1 r^2 + k2 r^4) + cx
//   v = fy y' (1 + k1 r^2 + k2 r^4) + cy
//
// (the Ball Blaster report's model, section 4.2: K with f, the principal point and two
// radial terms; the AVBSLS robot's 320 x 240 camera is the same model without k).

#include <array>
#include <optional>

namespace touchline::hal {

struct CameraIntrinsics {
  int width = 0;
  int height = 0;
  double fx = 0.0;  // focal length in pixels
  double fy = 0.0;
  double cx = 0.0;  // principal point, pixels (the centre of pixel (0, 0) is at 0, 0)
  double cy = 0.0;
  double k1 = 0.0;  // radial distortion
  double k2 = 0.0;

  // A distortion-free camera of the given horizontal field of view, principal point at
  // the image centre, square pixels.
  static CameraIntrinsics from_fov(int width, int height, double horizontal_fov_rad);
};

using Vec3 = std::array<double, 3>;
using Pixel = std::array<double, 2>;  // u (column), v (row)

// The pixel where a point in the camera frame appears; nullopt behind the camera. The pixel
// may lie outside the image.
std::optional<Pixel> project(const CameraIntrinsics& k, const Vec3& point_camera);

// The undistorted normalised coordinates (x', y') of a pixel: the ray (x', y', 1) through
// it. Inverts the distortion by fixed-point iteration, which converges for modest k1, k2
// (|k1| up to about 0.2 over a 60 degree view); for strong distortion it may not, so a
// caller that needs certainty reprojects the result (the renderer does).
std::array<double, 2> unproject(const CameraIntrinsics& k, const Pixel& pixel);

// An omnidirectional (catadioptric) camera: a camera looking up into a mirror with a single
// effective viewpoint (the ERSOW robot's hyperbolic mirror), in the unified sphere model
// (Geyer and Daniilidis; Mei and Rives): a point X is put on the unit sphere, then
//
//   x = Xs_x / (Xs_z + xi),  y = Xs_y / (Xs_z + xi),  u = gamma x + cx,  v = gamma y + cy
//
// xi = 0 is a pinhole, xi = 1 a parabolic mirror, in between a hyperbolic one. Frame: z
// along the mirror's axis pointing down at the floor (the image centre sees straight down),
// x to the image's right, y down the image. Only the ring between inner_radius_px (the
// camera's own reflection) and outer_radius_px (the mirror's rim) shows the world.
struct OmniIntrinsics {
  int width = 0;
  int height = 0;
  double xi = 0.9;
  double gamma = 0.0;  // generalised focal length, pixels
  double cx = 0.0;
  double cy = 0.0;
  double inner_radius_px = 0.0;
  double outer_radius_px = 0.0;
};

std::optional<Pixel> project(const OmniIntrinsics& k, const Vec3& point_camera);
// The unit ray through a pixel; nullopt outside the mirror's ring.
std::optional<Vec3> unproject(const OmniIntrinsics& k, const Pixel& pixel);

}  // namespace touchline::hal
