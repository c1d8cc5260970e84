// The SanBot hybrid system end to end on its own home (boards/fields/sanbot-home.toml): the
// omnidirectional camera (the sim-sanbot board's cone mirror) finds candidates, the robot
// turns its front camera to a candidate's bearing (sec. 4.4), and the front camera reads the
// code in the column that bearing gives. The code read must be the landmark that is at that
// bearing, and its payload the field's. The front camera is the paper's 1280 x 1024 (sec. 3;
// the board's head camera is 320 x 240, too coarse to read a code 2 m away), 60 degrees,
// fixed on the chassis at the codes' height (0.15 m, as the field file assumes).

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "qr_frames.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/omni_camera.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/vision/omni_candidates.hpp"
#include "touchline/vision/qr_landmark.hpp"

namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
namespace field = touchline::field;
namespace vision = touchline::vision;
namespace test = touchline::test;

namespace {

TEST(HybridRead, TheOmniCameraGuidesTheFrontCameraToTheRightCode) {
  const auto board = touchline::boards::load_board(TOUCHLINE_SOURCE_DIR "/boards/sim-sanbot.toml");
  const auto omni_model = touchline::boards::omni_camera_model(board);
  const auto& omni = omni_model.intrinsics;
  const field::Field home = touchline::boards::load_field(TOUCHLINE_SOURCE_DIR "/boards/fields/sanbot-home.toml");
  const auto front = hal::CameraIntrinsics::from_fov(1280, 1024, hal::deg_to_rad(60.0));
  mocks::SceneRenderer omni_renderer(home, omni);
  mocks::SceneRenderer front_renderer(home, front);
  mocks::SceneBall no_ball;
  no_ball.visible = false;

  // In room A, 2 m south of L3 (which faces south), turned away from it.
  const hal::Pose2 robot{0.9, -0.6, -0.4};
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(omni.width) * omni.height * 3);
  omni_renderer.render(mocks::omni_camera_pose(robot, {0.0, omni_model.viewpoint_height_m}), no_ball, rgb);
  const auto omni_frame = test::to_yuyv(rgb, omni.width, omni.height, 2.0, 1);
  vision::OmniCandidateFinder finder(omni, {});
  std::array<vision::OmniCandidate, 16> candidates;
  const std::size_t n = finder.find(omni_frame.view(), candidates);
  ASSERT_GT(n, 0u);

  const vision::PayloadLimits limits{home.length_m / 2, home.width_m / 2, 0.05, 0.05, 0.5};
  vision::QrLandmarkReader reader(limits);
  int read_l3 = 0;
  std::size_t reads = 0;
  for (std::size_t i = 0; i < n; ++i) {
    // Turn to the candidate and read in the +-8 degree column straight ahead.
    const hal::Pose2 turned{robot.x_m, robot.y_m, robot.theta_rad + candidates[i].bearing_rad};
    std::vector<std::uint8_t> view(static_cast<std::size_t>(front.width) * front.height * 3);
    front_renderer.render(mocks::camera_pose(turned, {0.0, 0.15}, 0.0, 0.0), no_ball, view);
    const auto frame = test::to_yuyv(view, front.width, front.height, 2.0, 10 + i);
    std::array<vision::QrLandmark, 2> read;
    const std::size_t got = reader.read(frame.view(), read, vision::region_for_bearing(front, 0.0, hal::deg_to_rad(8.0)));
    for (std::size_t r = 0; r < got; ++r) {
      // The landmark read is the one at the candidate's bearing.
      const auto& p = read[r].payload;
      const double truth = std::atan2(p.y_m - robot.y_m, p.x_m - robot.x_m) - robot.theta_rad;
      EXPECT_LT(std::abs(std::remainder(truth - candidates[i].bearing_rad, 2 * std::numbers::pi)), hal::deg_to_rad(1.0))
          << "read L" << p.id << " for the candidate at " << hal::rad_to_deg(candidates[i].bearing_rad) << " deg";
      const auto& c = home.coded_landmarks.at(static_cast<std::size_t>(p.id - 1));
      EXPECT_NEAR(p.x_m, c.center[0], 1e-9);
      EXPECT_NEAR(p.y_m, c.center[1], 1e-9);
      read_l3 += p.id == 3;
      ++reads;
    }
  }
  EXPECT_EQ(read_l3, 1) << n << " candidates";
  // Here every candidate is a code, and each is read: L1, L2 (on the cupboard), L3, and L4
  // through the doorway 3.7 m away (measured: four candidates, four reads).
  EXPECT_EQ(reads, n);
  EXPECT_GE(n, 4u);
  EXPECT_EQ(reader.stats().decoded, reader.stats().accepted);  // every code in the home is ours
}

}  // namespace
