// The SAURO infrared beacons: bright spots and their sub-pixel centres. Two kinds of
// frames: discs the test draws itself, anti-aliased (each pixel's coverage found by 16 x 16
// supersampling) at known sub-pixel centres, with and without noise, as grey and as YUYV;
// and the SAURO room (boards/fields/sauro-lab.toml) as the simulator renders it, whose
// LEDs must come out where the camera model projects them: with dark walls as plain
// spheres, and as sim-sauro's camera sees the room, lights through its exposure and lens.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "heap_counter.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/robot.hpp"
#include "touchline/boards/vision_config.hpp"
#include "touchline/vision/colour_space.hpp"
#include "touchline/vision/frame_pipeline.hpp"
#include "touchline/vision/view_geometry.hpp"
#include "touchline/hal/camera_model.hpp"
#include "touchline/mocks/scene_renderer.hpp"
#include "touchline/vision/beacon_detector.hpp"

namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
namespace field = touchline::field;
namespace vision = touchline::vision;

namespace {

constexpr int kW = 320;
constexpr int kH = 240;

struct Disc {
  double u, v, radius;
};

// A dark frame (luma 30) with bright discs (luma 230 where fully covered), anti-aliased.
std::vector<std::uint8_t> draw_discs(const std::vector<Disc>& discs, double noise_std, std::uint64_t seed) {
  std::vector<double> luma(static_cast<std::size_t>(kW) * kH, 30.0);
  for (const auto& d : discs) {
    const int u0 = static_cast<int>(std::floor(d.u - d.radius - 1)), u1 = static_cast<int>(std::ceil(d.u + d.radius + 1));
    const int v0 = static_cast<int>(std::floor(d.v - d.radius - 1)), v1 = static_cast<int>(std::ceil(d.v + d.radius + 1));
    for (int v = v0; v <= v1; ++v)
      for (int u = u0; u <= u1; ++u) {
        int inside = 0;
        for (int sy = 0; sy < 16; ++sy)
          for (int sx = 0; sx < 16; ++sx) {
            const double x = u - 0.5 + (sx + 0.5) / 16.0 - d.u, y = v - 0.5 + (sy + 0.5) / 16.0 - d.v;
            inside += x * x + y * y <= d.radius * d.radius;
          }
        luma[static_cast<std::size_t>(v) * kW + u] += 200.0 * inside / 256.0;
      }
  }
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, noise_std);
  std::vector<std::uint8_t> out(luma.size());
  for (std::size_t i = 0; i < luma.size(); ++i)
    out[i] = static_cast<std::uint8_t>(std::clamp(std::lround(luma[i] + (noise_std > 0 ? n(rng) : 0.0)), 0L, 255L));
  return out;
}

std::vector<Disc> random_discs(std::uint64_t seed, int count) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> r(1.5, 6.0), frac(0.0, 1.0);
  std::vector<Disc> out;
  for (int i = 0; i < count; ++i) {  // on a grid of cells 40 px apart, so none touch
    const int cell_u = i % 7, cell_v = i / 7;
    out.push_back({25.0 + 45.0 * cell_u + 10.0 * frac(rng), 25.0 + 45.0 * cell_v + 10.0 * frac(rng), r(rng)});
  }
  return out;
}

// The worst centre error over the discs; every disc must be found once.
double worst_error(const std::vector<Disc>& discs, std::span<const vision::BeaconSpot> spots) {
  EXPECT_EQ(spots.size(), discs.size());
  double worst = 0.0;
  for (const auto& d : discs) {
    double best = 1e9;
    for (const auto& s : spots) best = std::min(best, std::hypot(s.u - d.u, s.v - d.v));
    worst = std::max(worst, best);
  }
  return worst;
}

}  // namespace

TEST(BeaconDetector, SubPixelCentresOfAntiAliasedDiscs) {
  const auto discs = random_discs(3, 35);
  const auto grey = draw_discs(discs, 0.0, 1);
  vision::BeaconDetector detector(kW, kH, {.threshold = 130, .max_spots = 64});
  std::array<vision::BeaconSpot, 64> spots{};
  const auto r = detector.detect_grey(grey.data(), kW, spots);
  EXPECT_EQ(r.dropped, 0u);
  const double worst = worst_error(discs, std::span(spots).first(r.count));
  std::printf("35 discs, radius 1.5 to 6 px, no noise: worst centre error %.4f px\n", worst);
  EXPECT_LT(worst, 0.03);
  // The box centre of the thresholded pixels (no weighting) is much worse: the test can tell.
  double box_worst = 0.0;
  for (std::size_t i = 0; i < r.count; ++i) box_worst = std::max(box_worst, std::abs(spots[i].u - std::round(spots[i].u)));
  EXPECT_GT(box_worst, 0.2);  // the centres found are really off the pixel grid
}

TEST(BeaconDetector, NoisyYuyvFrameAndNoAllocation) {
  const auto discs = random_discs(11, 35);
  const auto grey = draw_discs(discs, 2.0, 5);
  // YUYV: luma in every other byte, neutral chroma.
  std::vector<std::uint8_t> yuyv(static_cast<std::size_t>(kW) * kH * 2, 128);
  for (std::size_t i = 0; i < grey.size(); ++i) yuyv[2 * i] = grey[i];
  vision::YuyvView view(yuyv.data(), kW, kH, static_cast<std::size_t>(kW) * 2);
  vision::BeaconDetector detector(kW, kH, {.threshold = 130, .max_spots = 64});
  std::array<vision::BeaconSpot, 64> spots{};
  const auto before = touchline::testing::heap_allocations();
  const auto r = detector.detect(view, spots);
  EXPECT_EQ(touchline::testing::heap_allocations(), before);
  const double worst = worst_error(discs, std::span(spots).first(r.count));
  std::printf("35 discs, luma noise 2: worst centre error %.4f px\n", worst);
  EXPECT_LT(worst, 0.1);
}

TEST(BeaconDetector, AreaLimitsAndCapacity) {
  std::vector<std::uint8_t> grey(static_cast<std::size_t>(kW) * kH, 20);
  for (int v = 10; v < 40; ++v)
    for (int u = 10; u < 60; ++u) grey[static_cast<std::size_t>(v) * kW + u] = 250;  // a lit window: 1500 px
  for (int i = 0; i < 5; ++i) grey[static_cast<std::size_t>(100) * kW + 20 + 10 * i] = 250;  // five one-pixel spots
  // A U shape: one component whose arms get different provisional labels first.
  for (int v = 150; v < 160; ++v) grey[static_cast<std::size_t>(v) * kW + 200] = grey[static_cast<std::size_t>(v) * kW + 204] = 250;
  for (int u = 200; u <= 204; ++u) grey[static_cast<std::size_t>(160) * kW + u] = 250;
  vision::BeaconDetector detector(kW, kH, {.max_area_px = 100, .max_spots = 4});
  std::array<vision::BeaconSpot, 8> spots{};
  const auto r = detector.detect_grey(grey.data(), kW, spots);
  EXPECT_EQ(r.count, 4u);    // the window is too big; of six spots, four fit
  EXPECT_EQ(r.dropped, 3u);
  EXPECT_NEAR(spots[0].u, 20.0, 1e-9);
  EXPECT_NEAR(spots[0].v, 100.0, 1e-9);
  EXPECT_EQ(spots[0].area_px, 1);
  vision::BeaconDetector all(kW, kH, {.max_area_px = 100});
  const auto r2 = all.detect_grey(grey.data(), kW, spots);
  ASSERT_EQ(r2.count, 6u);
  EXPECT_EQ(spots[5].area_px, 25);  // the U, one component
  EXPECT_THROW(vision::BeaconDetector(0, kH), std::invalid_argument);
  EXPECT_THROW(vision::BeaconDetector(kW, kH, {.min_area_px = 10, .max_area_px = 5}), std::invalid_argument);
}

TEST(BeaconDetector, SauroLedsWhereTheCameraModelPutsThem) {
  auto f = touchline::boards::load_field(std::string(TOUCHLINE_SOURCE_DIR) + "/boards/fields/sauro-lab.toml");
  ASSERT_EQ(f.beacons.size(), 3u);
  // The LEDs as plain shaded white spheres (no light of their own), which are no brighter
  // than the room's white walls: so the same room with dark walls (the renderer's edge walls
  // replaced by walls of their own). The next test has the room as its field file has it.
  for (auto& b : f.beacons) b.radiance = 0.0;
  f.walled = false;
  const double hx = f.length_m / 2.0, hy = f.width_m / 2.0;
  const field::Rgb dark{50, 50, 50};
  f.walls.push_back({{-hx, -hy}, {hx, -hy}, f.wall_height_m, dark});
  f.walls.push_back({{hx, -hy}, {hx, hy}, f.wall_height_m, dark});
  f.walls.push_back({{hx, hy}, {-hx, hy}, f.wall_height_m, dark});
  f.walls.push_back({{-hx, hy}, {-hx, -hy}, f.wall_height_m, dark});
  const auto k = hal::CameraIntrinsics::from_fov(kW, kH, 60.0 * std::numbers::pi / 180.0);
  mocks::SceneRenderer renderer(f, k);
  const mocks::CameraMount mount{0.05, 0.8};  // boards/sim-sauro.toml, head_camera
  vision::BeaconDetector detector(kW, kH, {.threshold = 150, .max_area_px = 200});
  int frames = 0;
  double worst = 0.0;
  for (double distance : {1.8, 2.5, 3.5})
    for (double yaw : {-0.1, 0.0, 0.12}) {
      // Facing +x toward the LED wall, the middle LED ahead.
      const auto& l2 = f.beacons[1].position;
      const hal::Pose2 robot{l2[0] - distance, l2[1] + 0.05, yaw};
      const auto cam = mocks::camera_pose(robot, mount, 0.0, 0.12);
      std::vector<std::uint8_t> rgb(static_cast<std::size_t>(kW) * kH * 3);
      mocks::SceneBall ball;
      ball.visible = false;
      renderer.render(cam, ball, rgb);
      std::vector<std::uint8_t> grey(static_cast<std::size_t>(kW) * kH);
      for (std::size_t i = 0; i < grey.size(); ++i)  // BT.601 luma, as a YUYV camera gives it
        grey[i] = static_cast<std::uint8_t>(std::lround(0.299 * rgb[3 * i] + 0.587 * rgb[3 * i + 1] + 0.114 * rgb[3 * i + 2]));
      std::array<vision::BeaconSpot, 16> spots{};
      const auto r = detector.detect_grey(grey.data(), kW, spots);
      SCOPED_TRACE(::testing::Message() << "distance " << distance << " yaw " << yaw);
      int expected = 0, in_frame = 0;
      for (const auto& b : f.beacons) {
        const auto p = hal::project(k, mocks::to_camera_frame(cam, {b.position[0], b.position[1], b.position[2]}));
        ASSERT_TRUE(p);
        if ((*p)[0] < -1 || (*p)[0] > kW || (*p)[1] < -1 || (*p)[1] > kH) continue;
        ++in_frame;  // near the edge: may be cut, found or not
        if ((*p)[0] < 3 || (*p)[0] > kW - 4 || (*p)[1] < 3 || (*p)[1] > kH - 4) continue;
        ++expected;
        double best = 1e9;
        for (std::size_t i = 0; i < r.count; ++i) best = std::min(best, std::hypot(spots[i].u - (*p)[0], spots[i].v - (*p)[1]));
        // One ray per pixel, no anti-aliasing: each axis quantised by up to half a pixel.
        EXPECT_LT(best, 0.75);
        worst = std::max(worst, best);
      }
      EXPECT_GE(r.count, static_cast<std::size_t>(expected));  // and nothing else is bright
      EXPECT_LE(r.count, static_cast<std::size_t>(in_frame));
      frames += expected > 0;
    }
  std::printf("SAURO LEDs in %d frames: worst centre error %.3f px\n", frames, worst);
  EXPECT_EQ(frames, 9);
}

// sim-sauro's camera (boards/sim-sauro.toml: exposure 0.5, lens blur 0.8 px) on the room as
// its field file has it (white walls, LEDs of radiance 300), through the board's own frame
// pipeline ([vision] beacon_threshold): at each of Table 1's eight stops, facing the middle
// LED with the head panned three ways, and facing away from them. Every LED in the frame is
// one spot at its projected pixel, and nothing else (walls, floor, ceiling, the edges
// between them) is a spot.
TEST(BeaconDetector, SimSaurosCameraSeesTheLedsAsSaturatedSpotsAndNothingElse) {
  namespace boards = touchline::boards;
  const auto board = boards::load_board(std::string(TOUCHLINE_SOURCE_DIR) + "/boards/sim-sauro.toml");
  boards::Robot robot(board, {});
  auto cfg = boards::vision_pipeline_config(board, "head_camera");
  ASSERT_TRUE(cfg.beacons);
  vision::FramePipeline pipeline(boards::vision_table(board), cfg);
  const auto& k = cfg.camera;
  const auto& role = board.device("head_camera")->role_params;
  const mocks::CameraMount mount{role.number("mount_forward_m"), role.number("mount_height_m")};
  const auto& field = board.field.model;
  const auto& l2 = field.beacons[1].position;
  const std::vector<std::array<double, 2>> stops = {{-4.046, -1.593}, {-3.205, 0.238}, {-1.403, -1.326},
                                                   {-0.736, -1.000}, {-0.731, 0.357},  {0.828, -0.902},
                                                   {1.825, 0.665},   {2.357, 1.812}};
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, board.device("head_camera")->backend_params.number("noise"));
  int seen = 0, frames = 0;
  double worst_px = 0.0, worst_bearing = 0.0;
  std::vector<std::uint8_t> rgb, yuyv;
  for (const auto& at : stops)
    for (const double pan : {-0.25, 0.0, 0.25, 3.0}) {  // 3 rad: the head looking back, no LED in view
      const double facing = std::atan2(l2[1] - at[1], l2[0] - at[0]);
      const hal::Pose2 pose{at[0], at[1], facing};
      const double tilt = 0.05;
      robot.render_view("head_camera", pose, pan, tilt, rgb);
      for (auto& b : rgb) b = static_cast<std::uint8_t>(std::clamp(std::lround(b + noise(rng)), 0L, 255L));
      yuyv.resize(static_cast<std::size_t>(k.width) * k.height * 2);
      vision::encode_yuyv(rgb, k.width, k.height, yuyv);
      hal::FrameView f;
      f.data = std::as_bytes(std::span(yuyv));
      f.width = static_cast<std::uint32_t>(k.width);
      f.height = static_cast<std::uint32_t>(k.height);
      f.stride_bytes = static_cast<std::uint32_t>(k.width * 2);
      f.pixel_format = hal::PixelFormat::yuyv;
      vision::Percepts p;
      pipeline.process(f, vision::HeadAngles{pan, tilt}, p);
      ASSERT_EQ(p.outcome, vision::FrameOutcome::processed);
      SCOPED_TRACE(::testing::Message() << "at " << at[0] << ", " << at[1] << " pan " << pan);
      const auto cam = mocks::camera_pose(pose, mount, pan, tilt);
      std::size_t expected = 0, near_edge = 0;
      for (const auto& b : field.beacons) {
        const auto c = mocks::to_camera_frame(cam, {b.position[0], b.position[1], b.position[2]});
        const auto px = c[2] > 0.0 ? hal::project(k, c) : std::nullopt;
        if (!px) continue;
        // Its light reaching into the frame from just past the edge, or cut by it: found or not.
        if ((*px)[0] > -4 && (*px)[0] < k.width + 3 && (*px)[1] > -4 && (*px)[1] < k.height + 3) ++near_edge;
        if ((*px)[0] < 4 || (*px)[0] > k.width - 5 || (*px)[1] < 4 || (*px)[1] > k.height - 5) continue;
        ++expected;
        double best = 1e9;
        std::size_t which = 0;
        for (std::size_t i = 0; i < p.beacon_count; ++i) {
          const double d = std::hypot(p.beacons[i].spot.u - (*px)[0], p.beacons[i].spot.v - (*px)[1]);
          if (d < best) best = d, which = i;
        }
        ASSERT_LT(best, 0.5) << "LED " << b.id << " projected at " << (*px)[0] << ", " << (*px)[1];
        EXPECT_EQ(p.beacons[which].spot.peak, 235);  // saturated: YUYV's studio-range white
        // Its bearing, from the camera's vertical (the pipeline's convention), against the truth.
        const double truth = std::atan2(b.position[1] - cam.position[1], b.position[0] - cam.position[0]) -
                             pose.theta_rad;
        const double error = std::abs(hal::wrap_angle(p.beacons[which].bearing_rad - truth));
        EXPECT_LT(error, 0.002);
        worst_px = std::max(worst_px, best);
        worst_bearing = std::max(worst_bearing, error);
        ++seen;
      }
      EXPECT_GE(p.beacon_count, expected);  // and nothing else is bright
      EXPECT_LE(p.beacon_count, near_edge);
      frames += expected > 0;
    }
  std::printf("sim-sauro's camera: %d LEDs in %d frames, worst centre %.3f px, worst bearing %.4f deg\n", seen, frames,
              worst_px, hal::rad_to_deg(worst_bearing));
  EXPECT_GE(seen, 60);
}
