#pragma once
// Test frames for the colour stages: the Ball Blaster field rendered by the simulated
// world's renderer, with each pixel's true colour class known exactly (the renderer paints
// flat field colours, so a clean pixel's class is the field colour it equals; sky and the
// floor beyond the field are unknown), then the camera's sensor noise, a colour cast, and
// YUYV encoding as the simulated camera does it.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <span>
#include <vector>

#include "touchline/boards/board.hpp"
#include "touchline/field/field.hpp"
#include "touchline/hal/camera.hpp"
#include "touchline/hal/camera_model.hpp"
#include "touchline/mocks/scene_renderer.hpp"
#include "touchline/vision/class_image.hpp"
#include "touchline/vision/colour_class.hpp"
#include "touchline/vision/colour_space.hpp"
#include "touchline/vision/colour_table.hpp"

namespace touchline::testing {

// A packed YUYV buffer as the frame a camera delivers (it must outlive the view).
inline hal::FrameView yuyv_view(const std::vector<std::uint8_t>& yuyv, int w, int h, std::uint64_t sequence,
                                hal::Timestamp t) {
  hal::FrameView f;
  f.data = std::as_bytes(std::span(yuyv));
  f.width = static_cast<std::uint32_t>(w);
  f.height = static_cast<std::uint32_t>(h);
  f.stride_bytes = static_cast<std::uint32_t>(w * 2);
  f.pixel_format = hal::PixelFormat::yuyv;
  f.sequence = sequence;
  f.capture_time = t;
  return f;
}

inline field::Field ballblaster_field() {
  return boards::load_field(std::string(TOUCHLINE_SOURCE_DIR) + "/boards/fields/ballblaster.toml");
}

struct TestFrame {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
  std::vector<vision::ColourClass> truth;  // per pixel
  std::vector<std::uint8_t> yuyv;

  vision::ColourClass truth_at(int u, int v) const { return truth[static_cast<std::size_t>(v) * width + u]; }
  // The pixel and its 3x3 neighbours have one true class (away from edges, where a YUYV
  // pair mixes two colours' chroma).
  bool interior(int u, int v) const {
    if (u < 1 || v < 1 || u >= width - 1 || v >= height - 1) return false;
    const auto c = truth_at(u, v);
    for (int dv = -1; dv <= 1; ++dv)
      for (int du = -2; du <= 2; ++du) {
        const int uu = std::clamp(u + du, 0, width - 1);
        if (truth_at(uu, v + dv) != c) return false;
      }
    return true;
  }
  void encode() {
    yuyv.resize(static_cast<std::size_t>(width) * height * 2);
    vision::encode_yuyv(rgb, width, height, yuyv);
  }
};

struct Shot {
  hal::Pose2 robot{};
  double pan = 0.0, tilt = -0.3;
  std::array<double, 2> ball{0.4, 0.0};
  bool ball_visible = true;
};

// The renderer paints field colours flat but shaded: a colour c appears as c * f with f
// from 0.7 (a goal's roof, a ball's underside) to 1, each channel rounded down. A pixel's
// class is the colour it is a shade of; the sky and the floor beyond the field are
// unknown.
inline vision::ColourClass class_of(const field::Rgb& x) {
  if (x == mocks::SceneRenderer::kSky || x == mocks::SceneRenderer::kFloorBeyond) return vision::kUnknown;
  for (const auto& name : field::color_names()) {
    const field::Rgb c = *field::named_color(name);
    const int cm = std::max({c.r, c.g, c.b});
    const int xm = std::max({x.r, x.g, x.b});
    const double f = (xm + 0.5) / cm;
    if (f < 0.65 || f > 1.01) continue;
    auto near = [f](int xc, int cc) { return std::abs(xc - cc * f) <= 1.5; };
    if (near(x.r, c.r) && near(x.g, c.g) && near(x.b, c.b)) return *vision::colour_class_named(name);
  }
  return vision::kUnknown;
}

// The clean frame and its truth, then noise of `noise_std` levels (seeded); not encoded.
inline TestFrame render_frame(const mocks::SceneRenderer& renderer, const Shot& shot, double noise_std,
                              std::uint64_t seed, double camera_height = 0.12) {
  TestFrame f;
  f.width = renderer.width();
  f.height = renderer.height();
  f.rgb.resize(static_cast<std::size_t>(f.width) * f.height * 3);
  mocks::SceneBall ball;
  ball.position_m = shot.ball;
  ball.visible = shot.ball_visible;
  const auto pose = mocks::camera_pose(shot.robot, {0.0, camera_height}, shot.pan, shot.tilt);
  renderer.render(pose, ball, f.rgb);
  f.truth.resize(static_cast<std::size_t>(f.width) * f.height);
  for (std::size_t i = 0; i < f.truth.size(); ++i) f.truth[i] = class_of({f.rgb[3 * i], f.rgb[3 * i + 1], f.rgb[3 * i + 2]});
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_std);
  if (noise_std > 0.0) {
    for (auto& b : f.rgb) b = static_cast<std::uint8_t>(std::clamp(std::lround(b + noise(rng)), 0L, 255L));
  }
  return f;
}

// c' = gain c + offset per channel, saturated: an exposure or white-balance change.
inline void colour_cast(TestFrame& f, std::array<double, 3> gain, std::array<double, 3> offset) {
  for (std::size_t i = 0; i < f.rgb.size(); ++i) {
    const std::size_t c = i % 3;
    f.rgb[i] = static_cast<std::uint8_t>(std::clamp(std::lround(gain[c] * f.rgb[i] + offset[c]), 0L, 255L));
  }
}

inline void paint(TestFrame& f, int u0, int v0, int w, int h, field::Rgb c) {
  for (int v = v0; v < v0 + h; ++v)
    for (int u = u0; u < u0 + w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * f.width + u;
      f.rgb[3 * i] = c.r;
      f.rgb[3 * i + 1] = c.g;
      f.rgb[3 * i + 2] = c.b;
      f.truth[i] = class_of(c);
    }
}

// Per class, how many interior pixels of the truth were classified right, and how many
// pixels were classified as it.
struct Confusion {
  std::array<std::array<std::uint64_t, vision::kMaxClasses>, vision::kMaxClasses> n{};  // [truth][got]
  double recall(vision::ColourClass c) const {
    std::uint64_t all = 0;
    for (auto x : n[c]) all += x;
    return all ? static_cast<double>(n[c][c]) / static_cast<double>(all) : 0.0;
  }
  double precision(vision::ColourClass c) const {
    std::uint64_t all = 0;
    for (std::size_t t = 0; t < vision::kMaxClasses; ++t) all += n[t][c];
    return all ? static_cast<double>(n[c][c]) / static_cast<double>(all) : 0.0;
  }
};

inline void count(const TestFrame& f, const vision::ClassImage& got, Confusion& out) {
  for (int v = 0; v < f.height; ++v)
    for (int u = 0; u < f.width; ++u)
      if (f.interior(u, v)) ++out.n[f.truth_at(u, v)][got.at(u, v)];
}

inline double deg(double d) { return d * 3.14159265358979323846 / 180.0; }

inline mocks::SceneRenderer renderer(int w = 320, int h = 240) {
  return mocks::SceneRenderer(ballblaster_field(), hal::CameraIntrinsics::from_fov(w, h, 60.0 * 3.14159265358979323846 / 180.0));
}

// Views of both goals, walls, lines and the ball at several distances.
inline std::vector<Shot> training_shots() {
  std::vector<Shot> s;
  s.push_back({{0.0, 0.0, 0.0}, 0.0, -0.3, {0.35, 0.05}});
  s.push_back({{0.0, 0.0, deg(180.0)}, 0.0, -0.25, {-0.5, -0.1}});
  s.push_back({{-0.3, 0.2, deg(-30.0)}, 0.0, -0.35, {0.0, 0.0}});
  s.push_back({{0.3, -0.2, deg(150.0)}, 0.0, -0.2, {-0.1, 0.1}});
  return s;
}

inline std::vector<vision::LabelledPixel> labelled(const std::vector<TestFrame>& frames) {
  std::vector<vision::LabelledPixel> out;
  for (const auto& f : frames) {
    const vision::YuyvView view(f.yuyv.data(), f.width, f.height, static_cast<std::size_t>(f.width) * 2);
    for (int v = 0; v < f.height; v += 1)
      for (int u = 0; u < f.width; u += 1)
        if (f.interior(u, v) && f.truth_at(u, v) != vision::kUnknown) out.push_back({view.at(u, v), f.truth_at(u, v)});
  }
  return out;
}

inline std::vector<TestFrame> frames_of(const std::vector<Shot>& shots, std::uint64_t seed) {
  const auto r = renderer();
  std::vector<TestFrame> out;
  for (const auto& s : shots) {
    out.push_back(render_frame(r, s, 2.0, seed++));
    out.back().encode();
  }
  return out;
}

inline Confusion judge(const vision::ColourTable& table, const std::vector<TestFrame>& frames) {
  Confusion c;
  for (const auto& f : frames) {
    vision::ClassImage img(f.width, f.height);
    table.classify(vision::YuyvView(f.yuyv.data(), f.width, f.height, static_cast<std::size_t>(f.width) * 2), img);
    count(f, img, c);
  }
  return c;
}

// A colour's class by name, for tests that name colours known to exist.
inline vision::ColourClass cls(const char* name) { return *vision::colour_class_named(name); }

// The table trained once on the standard training shots (seed 1), shared by the tests
// that need a trained table rather than a test of training itself.
inline const vision::ColourTable& trained_table() {
  static const vision::ColourTable t = vision::ColourTable::train(labelled(frames_of(training_shots(), 1)), {});
  return t;
}

// The frame an omnidirectional camera at `height_m` takes at `robot` (no ball): the sim
// camera's noise (`noise` levels), as YUYV.
inline std::vector<std::uint8_t> omni_yuyv_frame(const field::Field& f, const hal::OmniIntrinsics& k, double height_m,
                                                 const hal::Pose2& robot, std::uint64_t seed, double noise = 2.0) {
  mocks::SceneRenderer renderer(f, k);
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height) * 3);
  mocks::SceneBall no_ball;
  no_ball.visible = false;
  renderer.render(mocks::omni_camera_pose(robot, {0.0, height_m}), no_ball, rgb);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  for (auto& v : rgb) v = static_cast<std::uint8_t>(std::clamp(std::lround(v + n(rng)), 0L, 255L));
  std::vector<std::uint8_t> yuyv(static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height) * 2);
  vision::encode_yuyv(rgb, k.width, k.height, yuyv);
  return yuyv;
}

}  // namespace touchline::testing
