// AprilTag landmarks: tag36h11 tags the test draws itself (the family's own codes and bit
// positions, ray-traced through a known camera with 3 x 3 supersampling and sensor
// noise), read back with their ids, corners and pose against the exact truth.

#include <gtest/gtest.h>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
}

#include <cmath>
#include <random>
#include <vector>

#include "touchline/hal/camera_model.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/vision/apriltag_landmark.hpp"

namespace hal = touchline::hal;
namespace vision = touchline::vision;

namespace {

using Mat3 = std::array<std::array<double, 3>, 3>;

hal::Vec3 mul(const Mat3& r, const hal::Vec3& v) {
  return {r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2], r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
          r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2]};
}
hal::Vec3 mul_t(const Mat3& r, const hal::Vec3& v) {  // R^T v
  return {r[0][0] * v[0] + r[1][0] * v[1] + r[2][0] * v[2], r[0][1] * v[0] + r[1][1] * v[1] + r[2][1] * v[2],
          r[0][2] * v[0] + r[1][2] * v[1] + r[2][2] * v[2]};
}

// The tag's bitmap as printed, row-major from the top-left, true for white: drawn from the
// family's codes and bit positions (libapriltag's apriltag_to_image does the same, but the
// library does not export the function that frees its image).
std::vector<bool> tag_bitmap(const apriltag_family_t& f, int id, int& side) {
  side = f.total_width;
  std::vector<bool> white(static_cast<std::size_t>(side) * side, false);
  const int ring = f.width_at_border + (f.reversed_border ? 0 : 2);  // the white ring's side
  const int ring_start = (side - ring) / 2;
  for (int i = 0; i < ring; ++i) {
    const int a = ring_start, b = ring_start + ring - 1, c = ring_start + i;
    white[a * side + c] = white[b * side + c] = white[c * side + a] = white[c * side + b] = true;
  }
  const int border_start = (side - f.width_at_border) / 2;
  const std::uint64_t code = f.codes[id];
  for (std::uint32_t i = 0; i < f.nbits; ++i) {
    if ((code >> (f.nbits - i - 1)) & 1u) white[(f.bit_y[i] + border_start) * side + f.bit_x[i] + border_start] = true;
  }
  return white;
}

// A tag facing the camera, turned `yaw` about its vertical axis and `pitch` about its
// horizontal one; its axes (x right, y up, z out of the face) in the camera frame.
Mat3 tag_rotation(double yaw, double pitch) {
  const double cy = std::cos(yaw), sy = std::sin(yaw), cp = std::cos(pitch), sp = std::sin(pitch);
  // Head-on: x = (1,0,0), y = (0,-1,0), z = (0,0,-1); then yaw about camera y, pitch about x.
  const Mat3 head_on{{{1, 0, 0}, {0, -1, 0}, {0, 0, -1}}};
  const Mat3 ry{{{cy, 0, sy}, {0, 1, 0}, {-sy, 0, cy}}};
  const Mat3 rx{{{1, 0, 0}, {0, cp, -sp}, {0, sp, cp}}};
  Mat3 out{};
  auto prod = [](const Mat3& a, const Mat3& b) {
    Mat3 c{};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k) c[i][j] += a[i][k] * b[k][j];
    return c;
  };
  out = prod(ry, prod(rx, head_on));
  return out;
}

struct TagScene {
  hal::CameraIntrinsics k;
  Mat3 rotation{};
  hal::Vec3 translation{};
  double size_m = 0.16;
  std::vector<std::byte> grey;
  hal::FrameView view() const {
    hal::FrameView v;
    v.data = grey;
    v.width = static_cast<std::uint32_t>(k.width);
    v.height = static_cast<std::uint32_t>(k.height);
    v.stride_bytes = v.width;
    v.pixel_format = hal::PixelFormat::grey;
    return v;
  }
  // The corners in apriltag's order (bottom-left, bottom-right, top-right, top-left).
  std::array<hal::Pixel, 4> corners() const {
    const double h = size_m / 2;
    const hal::Vec3 local[4] = {{-h, -h, 0}, {h, -h, 0}, {h, h, 0}, {-h, h, 0}};
    std::array<hal::Pixel, 4> out{};
    for (int i = 0; i < 4; ++i) {
      const hal::Vec3 p = mul(rotation, local[i]);
      out[i] = hal::project(k, {p[0] + translation[0], p[1] + translation[1], p[2] + translation[2]}).value();
    }
    return out;
  }
};

TagScene draw_tag(int id, const hal::CameraIntrinsics& k, const Mat3& r, const hal::Vec3& t, std::uint64_t seed) {
  apriltag_family_t* family = tag36h11_create();
  int modules = 0;  // 10: the white ring included
  const std::vector<bool> bitmap = tag_bitmap(*family, id, modules);
  const double module_m = 0.16 / family->width_at_border;              // the black square is 8 modules
  TagScene s{k, r, t, 0.16, std::vector<std::byte>(static_cast<std::size_t>(k.width) * k.height)};
  const hal::Vec3 normal{r[0][2], r[1][2], r[2][2]};
  const double plane = normal[0] * t[0] + normal[1] * t[1] + normal[2] * t[2];
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 2.0);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      double sum = 0.0;
      for (int sv = 0; sv < 3; ++sv) {
        for (int su = 0; su < 3; ++su) {
          const auto xy = hal::unproject(k, {u + (su - 1) / 3.0, v + (sv - 1) / 3.0});
          const hal::Vec3 d{xy[0], xy[1], 1.0};
          const double along = normal[0] * d[0] + normal[1] * d[1] + normal[2] * d[2];
          double level = 120.0;  // the wall around the tag
          if (std::abs(along) > 1e-9) {
            const double depth = plane / along;
            const hal::Vec3 p{depth * d[0] - t[0], depth * d[1] - t[1], depth * d[2] - t[2]};
            const hal::Vec3 local = mul_t(r, p);
            const int col = static_cast<int>(std::floor(local[0] / module_m + modules / 2.0));
            const int row = static_cast<int>(std::floor(modules / 2.0 - local[1] / module_m));
            if (depth > 0 && col >= 0 && row >= 0 && col < modules && row < modules) {
              level = bitmap[static_cast<std::size_t>(row * modules + col)] ? 220.0 : 30.0;
            }
          }
          sum += level;
        }
      }
      s.grey[static_cast<std::size_t>(v) * k.width + u] =
          std::byte{static_cast<std::uint8_t>(std::lround(std::clamp(sum / 9.0 + noise(rng), 0.0, 255.0)))};
    }
  }
  tag36h11_destroy(family);
  return s;
}

double rotation_error_deg(const Mat3& a, const std::array<std::array<double, 3>, 3>& b) {
  double trace = 0.0;  // of a^T b
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) trace += a[j][i] * b[j][i];
  return hal::rad_to_deg(std::acos(std::clamp((trace - 1.0) / 2.0, -1.0, 1.0)));
}

const hal::CameraIntrinsics kLens = hal::CameraIntrinsics::from_fov(640, 480, hal::deg_to_rad(60.0));

struct Measured {
  double corner_px, position_m, rotation_deg;
};

Measured read_one(const TagScene& s, int id, vision::AprilTagReader& reader) {
  std::array<vision::AprilTagLandmark, 4> out;
  const std::size_t n = reader.read(s.view(), out);
  EXPECT_EQ(n, 1u);
  if (n != 1) return {1e9, 1e9, 1e9};
  EXPECT_EQ(out[0].id, id);
  EXPECT_EQ(out[0].hamming, 0);
  const auto truth = s.corners();
  double corner = 0.0;
  for (int i = 0; i < 4; ++i) {
    corner = std::max(corner, std::hypot(out[0].corners[i][0] - truth[i][0], out[0].corners[i][1] - truth[i][1]));
  }
  const auto& t = out[0].translation_m;
  const double position =
      std::hypot(t[0] - s.translation[0], t[1] - s.translation[1], t[2] - s.translation[2]);
  EXPECT_LT(out[0].reprojection_px, 1.0);
  return {corner, position, rotation_error_deg(s.rotation, out[0].rotation)};
}

TEST(AprilTagReader, ReadsIdCornersAndPoseAtSeveralDistancesAndAngles) {
  // A 0.16 m tag at 0.5 to 2 m, turned 0, 30 and -40 degrees and tilted 10, through a
  // 640 x 480 60 degree lens. Bounds: corners within 0.5 px; position within 0.75 % of the
  // distance; orientation within 2.5 degrees (measured: at most 0.33 px, 0.46 %, and 1.9
  // degrees for the head-on tag at 2 m, whose tilt is the least certain part of its pose).
  vision::AprilTagReader reader({}, kLens);
  int seed = 0;
  for (const double z : {0.5, 1.0, 2.0}) {
    for (const double yaw_deg : {0.0, 30.0, -40.0}) {
      const hal::Vec3 t{0.1 * z, -0.05 * z, z};
      const int id = 7 + seed++;
      const TagScene s = draw_tag(id, kLens, tag_rotation(hal::deg_to_rad(yaw_deg), hal::deg_to_rad(10.0)), t, seed);
      const Measured m = read_one(s, id, reader);
      EXPECT_LT(m.corner_px, 0.5) << "z " << z << " yaw " << yaw_deg;
      EXPECT_LT(m.position_m, 0.0075 * z) << "z " << z << " yaw " << yaw_deg;
      EXPECT_LT(m.rotation_deg, 2.5) << "z " << z << " yaw " << yaw_deg;
    }
  }
}

TEST(AprilTagReader, UsesTheLensDistortion) {
  // A barrel lens (k1 = -0.25): near the image's edge a pinhole fit would be centimetres off.
  hal::CameraIntrinsics k = kLens;
  k.k1 = -0.25;
  k.k2 = 0.05;
  const hal::Vec3 t{0.45, 0.25, 1.2};  // towards the corner of the image
  const TagScene s = draw_tag(3, k, tag_rotation(hal::deg_to_rad(20.0), 0.0), t, 99);
  vision::AprilTagReader reader({}, k);
  const Measured m = read_one(s, 3, reader);
  EXPECT_LT(m.corner_px, 0.5);
  EXPECT_LT(m.position_m, 0.0075 * 1.2);
  EXPECT_LT(m.rotation_deg, 2.5);
  vision::AprilTagReader pinhole({}, kLens);  // the same frame read as if undistorted
  std::array<vision::AprilTagLandmark, 1> out;
  ASSERT_EQ(pinhole.read(s.view(), out), 1u);
  const auto& wrong = out[0].translation_m;
  EXPECT_GT(std::hypot(wrong[0] - t[0], wrong[1] - t[1], wrong[2] - t[2]), 0.03);
}

TEST(AprilTagReader, FindsNothingInABlankFrameAndRejectsFramesItCannotRead) {
  vision::AprilTagReader reader({}, kLens);
  std::vector<std::byte> blank(640 * 480, std::byte{120});
  hal::FrameView v;
  v.data = blank;
  v.width = 640;
  v.height = 480;
  v.stride_bytes = 640;
  v.pixel_format = hal::PixelFormat::grey;
  std::array<vision::AprilTagLandmark, 1> out;
  EXPECT_EQ(reader.read(v, out), 0u);
  EXPECT_EQ(reader.unreadable_frames(), 0u);
  hal::FrameView small = v;
  small.width = 320;  // not the intrinsics' size
  EXPECT_EQ(reader.read(small, out), 0u);
  hal::FrameView rgb = v;
  rgb.pixel_format = hal::PixelFormat::rgb24;
  EXPECT_EQ(reader.read(rgb, out), 0u);
  EXPECT_EQ(reader.unreadable_frames(), 2u);
  EXPECT_THROW(vision::AprilTagReader({0.0}, kLens), std::invalid_argument);
  EXPECT_THROW(vision::AprilTagReader({}, hal::CameraIntrinsics{}), std::invalid_argument);
}

}  // namespace
