#pragma once
// The pinhole camera with lens distortion, in OpenCV's convention, so a calibration
// from OpenCV (camera matrix and k1, k2, p1, p2, k3) carries over unchanged. Camera
// frame: x right, y down, z forward (along the optical axis), metres.
//
//   x' = X / Z,  y' = Y / Z,  r^2 = x'^2 + y'^2,  radial = 1 + k1 r^2 + k2 r^4 + k3 r^6
//   x'' = x' radial + 2 p1 x' y' + p2 (r^2 + 2 x'^2)
//   y'' = y' radial + p1 (r^2 + 2 y'^2) + 2 p2 x' y'
//   u = fx x'' + cx,  v = fy y'' + cy
//
// (the Ball Blaster report's model, section 4.2: K with f, the principal point and two
// radial terms; the AVBSLS robot's 320 x 240 camera is the same model without k).

#include <array>
#include <optional>
#include <vector>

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
  double p1 = 0.0;  // tangential distortion
  double p2 = 0.0;
  double k3 = 0.0;  // radial, sixth order

  // A distortion-free camera of the given horizontal field of view, principal point at
  // the image centre, square pixels.
  static CameraIntrinsics from_fov(int width, int height, double horizontal_fov_rad);
};

using Vec3 = std::array<double, 3>;
using Pixel = std::array<double, 2>;  // u (column), v (row)

// The distorted normalised coordinates (x'', y'') of undistorted ones (x', y').
std::array<double, 2> distort(const CameraIntrinsics& k, const std::array<double, 2>& undistorted);

// The pixel where a point in the camera frame appears; nullopt behind the camera. The pixel
// may lie outside the image.
std::optional<Pixel> project(const CameraIntrinsics& k, const Vec3& point_camera);

// The undistorted normalised coordinates (x', y') of a pixel: the ray (x', y', 1) through
// it. Inverts the distortion by fixed-point iteration, which converges for modest k1, k2
// (|k1| up to about 0.2 over a 60 degree view); for strong distortion it may not, so a
// caller that needs certainty reprojects the result (the renderer does). For feature
// points every frame, vision::UndistortTable looks the ray up in a table instead.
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
//
// A mirror without a single viewpoint (the SanBot's cone with a rounded, parabolic tip,
// paper 003, Fig. 2) has no such formula. touchline traces it instead: a pinhole camera
// looks up along the axis at the mirror, each ray reflects off the mirror's profile, and
// the reflected ray's angle from the downward axis is tabulated against the pixel's radius
// from the image centre (the mirror is axially symmetric, so the azimuth carries over).
// Projection inverts the table. The reflected rays start on the mirror, up to its radius
// off the axis; the model puts them all at the axis, an error of at most that radius
// (3 cm for the SanBot's mirror) in the viewpoint, which is the reason the paper gives
// for trusting only the bearing of what its omnidirectional camera sees.
struct ConeMirror {
  double half_angle_rad = 0.0;  // between the cone's surface and its axis
  double tip_radius_m = 0.0;    // where the parabolic tip meets the cone (0: a sharp cone)
  double distance_m = 0.0;      // from the camera's lens up to the mirror's tip
  double radius_m = 0.0;        // the mirror's rim
};

enum class MirrorKind : unsigned char { unified, traced };

struct OmniIntrinsics {
  int width = 0;
  int height = 0;
  double xi = 0.9;
  double gamma = 0.0;  // generalised focal length, pixels
  double cx = 0.0;
  double cy = 0.0;
  double inner_radius_px = 0.0;
  double outer_radius_px = 0.0;
  // A traced mirror: the angle from the downward axis of the ray seen at pixel radius
  // i * kTraceStepPx, increasing with i (set-up time only: built by cone()).
  MirrorKind kind = MirrorKind::unified;
  std::vector<double> traced_angle_rad;
  static constexpr double kTraceStepPx = 0.25;

  // A camera of width x height looking up at a cone mirror, the rim at the image's
  // shorter half-side less two pixels, the tip (which shows the robot itself) masked.
  // Throws std::invalid_argument for a mirror that does not make a ring image (an angle
  // that folds back, a rim the camera cannot see).
  static OmniIntrinsics cone(int width, int height, const ConeMirror& mirror);
};

std::optional<Pixel> project(const OmniIntrinsics& k, const Vec3& point_camera);
// The unit ray through a pixel; nullopt outside the mirror's ring.
std::optional<Vec3> unproject(const OmniIntrinsics& k, const Pixel& pixel);

}  // namespace touchline::hal
