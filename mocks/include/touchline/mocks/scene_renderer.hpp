#pragma once
// Renders what a camera sees of the field: a ray per pixel, cast from the camera's pose
// through the lens model (pinhole with k1, k2, inverted once per pixel at construction),
// against the carpet and its painted lines, walls, goals, landmark poles, beacons and the
// ball, and the coded landmarks, drawn as real QR codes (libqrencode) that a decoder reads;
// the nearest hit gives the pixel's colour. Flat colours, as a colour-segmenting
// vision pipeline expects them; the camera device adds noise, blur and exposure drift.
//
// Beacons that glow (field::Beacon::radiance > 0, the SAURO room's infrared LEDs) are
// lights, not spheres: a light a centimetre across is a fraction of a pixel at a few metres,
// which one ray per pixel would hit or miss by chance, while a real camera's lens spreads
// its light over a few pixels and the sensor saturates there. So each visible light is
// added onto the traced image as its disc convolved with the lens's point spread function
// (CameraOptics), integrated over each pixel, then clipped as an 8-bit sensor clips. The
// exposure scales the room and the lights alike before that clip: a short exposure keeps
// the room mid-grey while an LED hundreds of times brighter than a lit wall still
// saturates.

#include <array>
#include <cstdint>
#include <optional>
#include <random>
#include <span>
#include <vector>

#include "touchline/field/field.hpp"
#include "touchline/hal/camera_model.hpp"
#include "touchline/hal/geometry.hpp"

namespace touchline::mocks {

// Where the camera sits on the robot: at the head's pivot, `forward_m` ahead of the
// robot's centre and `height_m` above the floor.
struct CameraMount {
  double forward_m = 0.0;
  double height_m = 0.3;
};

// The camera's pose in the field frame: its optical centre and its axes.
struct CameraPose {
  hal::Vec3 position{};
  hal::Vec3 forward{};  // the optical axis (camera z)
  hal::Vec3 left{};     // camera -x
  hal::Vec3 up{};       // camera -y
};

// The pose of a camera on a pan/tilt head (pan left positive, tilt up positive) on a robot.
CameraPose camera_pose(const hal::Pose2& robot, const CameraMount& mount, double pan_rad, double tilt_rad);

// The pose of an omnidirectional camera looking down through its mirror on a robot: its
// axis straight down, the image's up toward the robot's heading.
CameraPose omni_camera_pose(const hal::Pose2& robot, const CameraMount& mount);

// A point of the field frame in the camera frame (x right, y down, z forward).
hal::Vec3 to_camera_frame(const CameraPose& pose, const hal::Vec3& point);

// The camera's optics as far as brightness goes: `exposure` multiplies everything the
// camera sees (1: the renderer's colours as they are, a white wall at 225) before the
// sensor clips at 255; a point of light is imaged as a Gaussian of `psf_sigma_px` (lens
// blur and the sensor's charge spreading).
struct CameraOptics {
  double exposure = 1.0;
  double psf_sigma_px = 0.8;
};

struct SceneBall {
  std::array<double, 2> position_m{};
  double radius_m = 0.021;
  field::Rgb color{250, 120, 20};
  bool visible = true;
};

class SceneRenderer {
 public:
  SceneRenderer(field::Field field, hal::CameraIntrinsics intrinsics);
  SceneRenderer(field::Field field, hal::OmniIntrinsics intrinsics);

  int width() const { return width_; }
  int height() const { return height_; }
  bool omnidirectional() const { return omni_; }
  const hal::CameraIntrinsics& intrinsics() const { return intrinsics_; }  // of a perspective camera
  // Throws std::invalid_argument for an exposure that is not positive or a blur below 0.1 px.
  void set_optics(const CameraOptics& optics);
  // Each pixel of a perspective camera sees the scene at a point drawn at random within its
  // square (seeded, the same every frame) instead of at its centre: a sensor integrates over
  // its pixels, and a renderer that samples every centre puts every upright edge on a whole
  // pixel, which no sub-pixel measurement can undo. The draws dither edges as that
  // integration does; a measure fitted along an edge averages them. No effect on an omni camera.
  void set_pixel_jitter(std::uint64_t seed);
  const CameraOptics& optics() const { return optics_; }
  // Fills `rgb` (width * height * 3 bytes, row-major) with the view from `pose`.
  void render(const CameraPose& pose, const SceneBall& ball, std::span<std::uint8_t> rgb) const;
  // The colour of one pixel (for tests; the same code as render()).
  field::Rgb pixel(const CameraPose& pose, const SceneBall& ball, int u, int v) const;

  static constexpr field::Rgb kSky{175, 180, 190};
  static constexpr field::Rgb kFloorBeyond{90, 90, 90};

 private:
  void perspective_rays(std::mt19937_64* jitter);  // the rays_ table, at centres or jittered
  // What one pixel's ray may hit besides the floor: found per frame from each object's
  // bounding box projected into the image, so each ray tests only the few objects whose
  // box covers its pixel.
  struct Candidate {
    unsigned char kind = 0;  // 0 panel, 1 pole, 2 ball, 3 beacon
    std::uint16_t index = 0;
    int u0 = 0, u1 = -1, v0 = 0, v1 = -1;
    // Panels, per frame: the plane's distance term and the camera's coordinates along the
    // edges, so that a ray costs three dot products.
    double plane_k = 0.0;  // dot(normal, corner - origin)
    double origin_a = 0.0;  // dot(origin - corner, edge_a) / |edge_a|^2
    double origin_b = 0.0;
  };
  static constexpr std::size_t kMaxCandidates = 256;
  // A glowing beacon in view this frame: where its light falls, how widely, how much.
  struct Light {
    double u = 0.0, v = 0.0;            // its centre's pixel
    double inv_sqrt2_sigma = 1.0;       // 1 / (sqrt 2 sigma) of its blurred disc
    std::array<double, 3> energy{};     // r, g, b levels times pixels, summed over the image
    int u0 = 0, u1 = -1, v0 = 0, v1 = -1;  // the pixels it reaches (4 sigma)
  };
  static constexpr std::size_t kMaxLights = 16;
  struct Frame {
    std::array<Candidate, kMaxCandidates> candidates{};
    std::size_t count = 0;
    std::array<Light, kMaxLights> lights{};
    std::size_t light_count = 0;
  };
  struct Hit {
    double t = 0.0;  // along the ray; infinite for the sky
    field::Rgb color;
  };

  void find_candidates(const CameraPose& pose, const SceneBall& ball, Frame& frame) const;
  // The lights in view and not hidden behind something nearer (after find_candidates).
  void find_lights(const CameraPose& pose, const SceneBall& ball, Frame& frame) const;
  Hit trace(const hal::Vec3& origin, const hal::Vec3& dir, const SceneBall& ball, const Frame& frame, int u,
            int v) const;
  // A traced colour under the exposure, and the lights' share of pixel (u, v) on top, clipped.
  field::Rgb exposed(field::Rgb traced, const Frame& frame, int u, int v) const;
  static double light_share(const Light& light, int u, int v);  // of its energy that falls on (u, v)
  field::Rgb ground_color(double x, double y) const;

  struct Panel {  // a vertical or horizontal rectangle: corner + two edge vectors
    hal::Vec3 corner{};
    hal::Vec3 edge_a{};
    hal::Vec3 edge_b{};
    hal::Vec3 normal{};
    field::Rgb color;
    int texture = -1;  // a QR code's modules, seen from the side `normal` points to
    hal::Vec3 edge_a_scaled{};  // edge / |edge|^2: a point's coordinate along the edge by one dot
    hal::Vec3 edge_b_scaled{};
  };
  struct QrTexture {
    int modules = 0;                 // across, quiet zone included
    std::vector<std::uint8_t> dark;  // row-major from the top-left as printed
  };

  void build_scene();
  std::optional<hal::Pixel> to_pixel(const hal::Vec3& camera_point) const;

  field::Field field_;
  bool omni_ = false;
  hal::CameraIntrinsics intrinsics_;
  hal::OmniIntrinsics omni_intrinsics_;
  int width_ = 0;
  int height_ = 0;
  CameraOptics optics_;
  double monotonic_r2_ = 1e12;  // perspective: (x'^2 + y'^2) up to which the lens model grows
  // Per pixel, its ray in the camera frame (x right, y down, z forward): (x', y', 1) for a
  // perspective camera, the lifted unit ray for an omnidirectional one; all zero where the
  // mirror shows nothing.
  std::vector<std::array<float, 3>> rays_;
  std::vector<Panel> panels_;               // walls, goals, coded landmarks
  std::vector<QrTexture> textures_;
};

}  // namespace touchline::mocks
