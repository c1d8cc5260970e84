// Landmark candidates in the omnidirectional camera (SanBot paper sec. 4.3) on frames of the
// sim-sanbot board's cone-mirror camera (its parameters read from boards/sim-sanbot.toml),
// against the true bearings of the codes in the scene; and the maps, the duplicated ends
// and eq. (6) on their own.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "qr_frames.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/omni_camera.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/vision/omni_candidates.hpp"

namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
namespace field = touchline::field;
namespace vision = touchline::vision;
namespace test = touchline::test;

namespace {

using OmniCamera = touchline::boards::OmniCameraModel;

// The sim-sanbot board's cone-mirror camera, as its sim device renders through it.
OmniCamera sanbot_omni_camera() {
  return touchline::boards::omni_camera_model(touchline::boards::load_board(TOUCHLINE_SOURCE_DIR "/boards/sim-sanbot.toml"));
}

double angle_diff(double a, double b) { return std::remainder(a - b, 2.0 * std::numbers::pi); }

struct Placed {
  double bearing_rad, distance_m;  // from the robot, left of its heading positive
};

// A room whose grey walls are far away, with each code on a white board of its own facing
// the robot; the robot at `robot`. Returns the frame the omni camera sees.
test::YuyvFrame omni_frame(const OmniCamera& cam, const hal::Pose2& robot, const std::vector<Placed>& codes,
                           std::uint64_t seed) {
  field::Field f;
  f.length_m = 8.0;
  f.width_m = 8.0;
  f.walled = true;
  f.wall_height_m = 2.6;
  f.carpet = {200, 180, 150};  // beige, as the SanBot home's floor
  for (std::size_t i = 0; i < codes.size(); ++i) {
    const double world = robot.theta_rad + codes[i].bearing_rad;
    const double nx = std::cos(world), ny = std::sin(world);
    const double x = robot.x_m + codes[i].distance_m * nx, y = robot.y_m + codes[i].distance_m * ny;
    f.coded_landmarks.push_back({"L" + std::to_string(i), "TL1;id=2;x=2.150;y=-0.525;th=-120;s=0.165*96",
                                 {x, y, 0.15}, world + std::numbers::pi, 0.165});
    const double bx = x + 0.01 * nx, by = y + 0.01 * ny;
    f.walls.push_back({{bx - 0.4 * ny, by + 0.4 * nx}, {bx + 0.4 * ny, by - 0.4 * nx}, 2.6, {255, 255, 255}});
  }
  mocks::SceneRenderer r(f, cam.intrinsics);
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(cam.intrinsics.width) * cam.intrinsics.height * 3);
  mocks::SceneBall no_ball;
  no_ball.visible = false;
  r.render(mocks::omni_camera_pose(robot, {0.0, cam.viewpoint_height_m}), no_ball, rgb);
  return test::to_yuyv(rgb, cam.intrinsics.width, cam.intrinsics.height, 2.0, seed);
}

TEST(OmniCandidates, PanoramaSizeIsEquationFive) {
  const auto cam = sanbot_omni_camera();
  const vision::OmniCandidateFinder finder(cam.intrinsics, {});
  const int h = static_cast<int>(std::lround(cam.intrinsics.outer_radius_px - cam.intrinsics.inner_radius_px));
  EXPECT_EQ(finder.panorama_height(), h);
  EXPECT_EQ(finder.panorama_width(), static_cast<int>(std::lround(std::numbers::pi * h)));
}

TEST(OmniCandidates, BearingOfAColumnIsEquationSix) {
  const auto cam = sanbot_omni_camera();
  const vision::OmniCandidateFinder finder(cam.intrinsics, {});
  const double w = finder.panorama_width(), wd = finder.duplicated_columns();
  EXPECT_NEAR(finder.bearing_of_column(wd + w / 2), 0.0, 1e-12);                          // the heading
  EXPECT_NEAR(finder.bearing_of_column(wd + w / 4), std::numbers::pi / 2, 1e-12);          // left
  EXPECT_NEAR(finder.bearing_of_column(wd + 3 * w / 4), -std::numbers::pi / 2, 1e-12);     // right
  EXPECT_NEAR(std::abs(finder.bearing_of_column(wd)), std::numbers::pi, 1e-12);            // behind
  // A duplicated column has the bearing of the one it copies.
  EXPECT_NEAR(angle_diff(finder.bearing_of_column(wd / 2), finder.bearing_of_column(wd / 2 + w)), 0.0, 1e-12);
}

TEST(OmniCandidates, TheEndsAreDuplicated) {
  const auto cam = sanbot_omni_camera();
  vision::OmniCandidateFinder finder(cam.intrinsics, {});
  const auto frame = omni_frame(cam, {0.0, 0.0, 0.0}, {{3.0, 1.5}}, 1);
  std::array<vision::OmniCandidate, 8> out;
  finder.find(frame.view(), out);
  const int w = finder.panorama_width(), wd = finder.duplicated_columns(), wide = w + 2 * wd;
  const std::uint8_t* p = finder.panorama();
  int differ = 0;
  for (int y = 0; y < finder.panorama_height(); ++y) {
    for (int c = 0; c < wd; ++c) {
      differ += p[y * wide + c] != p[y * wide + c + w];                 // left end = the last W_d
      differ += p[y * wide + wd + w + c] != p[y * wide + wd + c];       // right end = the first W_d
    }
  }
  // The same map in both places, up to the float rounding of sin and cos of equal angles.
  EXPECT_LT(differ, finder.panorama_height() * wd / 100);
}

TEST(OmniCandidates, FindsEachCodeAtItsTrueBearing) {
  // Codes all around, 1.2 to 3 m away (at 1.2 m the code reaches the ring's inner edge);
  // one of them across the panorama's seam (behind the robot). Each must be found within
  // 1 degree of its true bearing (the paper: better than 1 degree in most cases), and no
  // candidate may be far from every code.
  const auto cam = sanbot_omni_camera();
  vision::OmniCandidateFinder finder(cam.intrinsics, {});
  const std::vector<std::vector<Placed>> scenes = {
      {{0.0, 1.5}, {1.2, 2.0}, {-2.0, 1.2}, {3.0, 2.5}},
      {{std::numbers::pi, 1.8}, {0.5, 3.0}, {-0.7, 1.6}},
      {{-3.1, 2.2}, {2.2, 1.4}, {-1.4, 2.8}},
  };
  std::uint64_t seed = 0;
  for (const auto& codes : scenes) {
    const hal::Pose2 robot{0.3, -0.2, 0.4 * static_cast<double>(seed)};
    const auto frame = omni_frame(cam, robot, codes, ++seed);
    std::array<vision::OmniCandidate, 16> out;
    const std::size_t n = finder.find(frame.view(), out);
    for (const auto& code : codes) {
      double best = 1e9;
      for (std::size_t i = 0; i < n; ++i) best = std::min(best, std::abs(angle_diff(out[i].bearing_rad, code.bearing_rad)));
      EXPECT_LT(hal::rad_to_deg(best), 1.0) << "scene " << seed << ": the code at "
                                            << hal::rad_to_deg(code.bearing_rad) << " deg";
    }
    for (std::size_t i = 0; i < n; ++i) {
      double best = 1e9;
      for (const auto& code : codes) best = std::min(best, std::abs(angle_diff(out[i].bearing_rad, code.bearing_rad)));
      EXPECT_LT(hal::rad_to_deg(best), 2.0) << "scene " << seed << ": a candidate at "
                                            << hal::rad_to_deg(out[i].bearing_rad) << " deg is no code";
    }
    EXPECT_EQ(n, codes.size()) << "scene " << seed;
  }
}

TEST(OmniCandidates, AnEmptyRoomHasNoCandidates) {
  const auto cam = sanbot_omni_camera();
  vision::OmniCandidateFinder finder(cam.intrinsics, {});
  const auto frame = omni_frame(cam, {0.5, 0.5, 1.0}, {}, 7);
  std::array<vision::OmniCandidate, 4> out;
  EXPECT_EQ(finder.find(frame.view(), out), 0u);
}

TEST(OmniCandidates, RejectsFramesAndRingsItCannotUse) {
  const auto cam = sanbot_omni_camera();
  vision::OmniCandidateFinder finder(cam.intrinsics, {});
  std::vector<std::byte> bytes(16);
  hal::FrameView v;
  v.data = bytes;
  v.width = 640;
  v.height = 640;
  v.stride_bytes = 1280;
  v.pixel_format = hal::PixelFormat::yuyv;  // far too few bytes
  std::array<vision::OmniCandidate, 1> out;
  EXPECT_EQ(finder.find(v, out), 0u);
  EXPECT_EQ(finder.unreadable_frames(), 1u);
  hal::OmniIntrinsics bad = cam.intrinsics;
  bad.inner_radius_px = bad.outer_radius_px;
  EXPECT_THROW(vision::OmniCandidateFinder(bad, {}), std::invalid_argument);
  bad = cam.intrinsics;
  bad.cx = 100.0;  // the ring leaves the image
  EXPECT_THROW(vision::OmniCandidateFinder(bad, {}), std::invalid_argument);
}

}  // namespace
