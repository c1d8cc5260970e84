// The colour pipeline's cost per frame, on rendered YUYV frames of the Ball Blaster field
// (the ball 0.5 m ahead), each case paired with a baseline that gets the same answer the
// plain OpenCV way, in the same run:
//   Classify<W>x<H>/touchline   the lookup table over every pixel into a class image
//   Classify<W>x<H>/baseline    cvtColor YUYV -> BGR -> HSV, inRange per class (5 masks)
//   Pipeline<W>x<H>/touchline   the robot's vision::FramePipeline, as boards/sim.toml sets
//                               it up (its H,S table; adaptive sampling, the 3x3 filter on
//                               ball and goal classes, horizon and floor rules, the ball,
//                               both goals' corners, bearings and distances)
//   Pipeline<W>x<H>/baseline    cvtColor to HSV, inRange for ball and goals, a 3x3 opening
//                               of each, the rows above the horizon cleared, findContours
//                               on the ball's mask, the largest contour's centroid (no goal
//                               corners: the baseline does less than the pipeline)
// for 320x240, 640x480 and 1280x720. Both pipelines must find the ball within 2 pixels of
// each other, or the case fails. Goals (issue #8): the pipeline at most 1 ms per 320x240
// and 3 ms per 640x480 frame, and at least 5 times faster than its baseline.

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "touchline/boards/board.hpp"
#include "touchline/boards/vision_config.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/mocks/scene_renderer.hpp"
#include "touchline/vision/adaptive_sampling.hpp"
#include "touchline/vision/ball_detector.hpp"
#include "touchline/vision/class_filter.hpp"
#include "touchline/vision/colour_space.hpp"
#include "touchline/vision/colour_table.hpp"
#include "touchline/vision/frame_pipeline.hpp"

namespace vision = touchline::vision;
namespace hal = touchline::hal;
namespace mocks = touchline::mocks;

namespace {

constexpr double kTilt = -0.2;
constexpr double kHeight = 0.12;

touchline::boards::Board sim_board() { return touchline::boards::load_board(TOUCHLINE_SOURCE_DIR "/boards/sim.toml"); }

// The classes of boards/sim.toml's [vision] H,S boxes as OpenCV HSV ranges (H in 0..180,
// S and V in 0..255), for the baselines.
struct Class {
  const char* name;
  cv::Scalar lo, hi;
};
std::vector<Class> classes() {
  return {
      {"orange", {5, 150, 60}, {18, 255, 255}},  {"yellow", {20, 150, 60}, {35, 255, 255}},
      {"green", {45, 100, 40}, {80, 255, 255}},  {"blue", {100, 120, 60}, {125, 255, 255}},
      {"white", {0, 0, 200}, {180, 40, 255}},
  };
}

// The robot's table: boards/sim.toml's H,S boxes.
const vision::ColourTable& table() {
  static const vision::ColourTable t = touchline::boards::vision_table(sim_board());
  return t;
}

struct Frame {
  hal::CameraIntrinsics k;
  std::vector<std::uint8_t> yuyv;
};

// The ball 0.5 m ahead of a robot looking down the field at the yellow goal, with sensor
// noise of 2 levels.
Frame frame(int w, int h) {
  Frame f;
  f.k = hal::CameraIntrinsics::from_fov(w, h, hal::deg_to_rad(60.0));
  mocks::SceneRenderer renderer(touchline::boards::load_field(TOUCHLINE_SOURCE_DIR "/boards/fields/ballblaster.toml"),
                                f.k);
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w) * h * 3);
  mocks::SceneBall ball;
  ball.position_m = {-0.1, 0.05};
  renderer.render(mocks::camera_pose({-0.6, 0.0, 0.0}, {0.0, kHeight}, 0.0, kTilt), ball, rgb);
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 2.0);
  for (auto& b : rgb) b = static_cast<std::uint8_t>(std::clamp(std::lround(b + noise(rng)), 0L, 255L));
  f.yuyv.resize(static_cast<std::size_t>(w) * h * 2);
  vision::encode_yuyv(rgb, w, h, f.yuyv);
  return f;
}

vision::YuyvView view_of(const Frame& f) {
  return vision::YuyvView(f.yuyv.data(), f.k.width, f.k.height, static_cast<std::size_t>(f.k.width) * 2);
}

void BM_Classify_touchline(benchmark::State& state, int w, int h) {
  const Frame f = frame(w, h);
  vision::ClassImage img(w, h);
  for (auto _ : state) {
    table().classify(view_of(f), img);
    benchmark::DoNotOptimize(img.row(0));
  }
}

void BM_Classify_baseline(benchmark::State& state, int w, int h) {
  const Frame f = frame(w, h);
  const cv::Mat yuyv(h, w, CV_8UC2, const_cast<std::uint8_t*>(f.yuyv.data()));
  cv::Mat bgr, hsv;
  const auto cs = classes();
  std::vector<cv::Mat> masks(cs.size());
  for (auto _ : state) {
    cv::cvtColor(yuyv, bgr, cv::COLOR_YUV2BGR_YUYV);
    cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
    for (std::size_t i = 0; i < cs.size(); ++i) cv::inRange(hsv, cs[i].lo, cs[i].hi, masks[i]);
    benchmark::DoNotOptimize(masks.back().data);
  }
}

// The robot's pipeline as boards/sim.toml configures it, on this frame's camera (mounted
// where the frame was rendered from); run() does one frame and returns the ball.
struct Pipeline {
  explicit Pipeline(const hal::CameraIntrinsics& k) : pipeline_(make(k)) {}
  static vision::FramePipeline make(const hal::CameraIntrinsics& k) {
    const auto board = sim_board();
    auto config = touchline::boards::vision_pipeline_config(board, "head_camera");
    config.camera = k;
    config.camera_height_m = kHeight;
    config.camera_forward_m = 0.0;
    return vision::FramePipeline(table(), config);
  }
  const vision::BallSighting& run(const hal::FrameView& frame) {
    pipeline_.process(frame, vision::HeadAngles{0.0, kTilt}, percepts_);
    return percepts_.ball;
  }
  vision::FramePipeline pipeline_;
  vision::Percepts percepts_;
};

// The plain OpenCV way to the same ball; returns its centroid (or -1, -1).
struct Baseline {
  explicit Baseline(const hal::CameraIntrinsics& k) : k_(k) {}
  cv::Point2d run(const cv::Mat& yuyv) {
    cv::cvtColor(yuyv, bgr_, cv::COLOR_YUV2BGR_YUYV);
    cv::cvtColor(bgr_, hsv_, cv::COLOR_BGR2HSV);
    const auto cs = classes();
    const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, {3, 3});
    for (std::size_t i : {0U, 1U, 3U}) {  // orange, yellow, blue
      cv::inRange(hsv_, cs[i].lo, cs[i].hi, mask_[i]);
      cv::morphologyEx(mask_[i], mask_[i], cv::MORPH_OPEN, kernel);
    }
    const int horizon = std::clamp(static_cast<int>(std::ceil(vision::horizon_row(k_, kTilt))), 0, k_.height);
    if (horizon > 0) mask_[0].rowRange(0, horizon).setTo(0);
    cv::findContours(mask_[0], contours_, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    double best = 0.0;
    cv::Point2d centre{-1.0, -1.0};
    for (const auto& c : contours_) {
      const cv::Moments m = cv::moments(c);
      if (m.m00 > best) {
        best = m.m00;
        centre = {m.m10 / m.m00, m.m01 / m.m00};
      }
    }
    return centre;
  }
  hal::CameraIntrinsics k_;
  cv::Mat bgr_, hsv_;
  std::array<cv::Mat, 4> mask_;
  std::vector<std::vector<cv::Point>> contours_;
};

void BM_Pipeline_touchline(benchmark::State& state, int w, int h) {
  const Frame f = frame(w, h);
  Pipeline p(f.k);
  const cv::Mat yuyv(h, w, CV_8UC2, const_cast<std::uint8_t*>(f.yuyv.data()));
  const auto other = Baseline(f.k).run(yuyv);
  hal::FrameView fv;
  fv.data = std::as_bytes(std::span(f.yuyv));
  fv.width = static_cast<std::uint32_t>(w);
  fv.height = static_cast<std::uint32_t>(h);
  fv.stride_bytes = static_cast<std::uint32_t>(w * 2);
  const auto ball = p.run(fv);
  if (!ball.seen || std::hypot(ball.u - other.x, ball.v - other.y) > 2.0) {
    state.SkipWithError("touchline and the OpenCV baseline disagree on the ball");
  }
  if (p.percepts_.goal_count == 0) state.SkipWithError("the pipeline does not see the yellow goal ahead");
  for (auto _ : state) benchmark::DoNotOptimize(p.run(fv).u);
  state.counters["ball_u"] = ball.u;
  state.counters["ball_v"] = ball.v;
}

void BM_Pipeline_baseline(benchmark::State& state, int w, int h) {
  const Frame f = frame(w, h);
  Baseline b(f.k);
  const cv::Mat yuyv(h, w, CV_8UC2, const_cast<std::uint8_t*>(f.yuyv.data()));
  const auto centre = b.run(yuyv);
  for (auto _ : state) benchmark::DoNotOptimize(b.run(yuyv));
  state.counters["ball_u"] = centre.x;
  state.counters["ball_v"] = centre.y;
}

}  // namespace

#define VISION_CASE(fn, name, w, h) \
  BENCHMARK_CAPTURE(fn, name, w, h)->Name(#name)->UseRealTime()->Unit(benchmark::kMicrosecond)

VISION_CASE(BM_Classify_touchline, Classify320x240/touchline, 320, 240);
VISION_CASE(BM_Classify_baseline, Classify320x240/baseline, 320, 240);
VISION_CASE(BM_Classify_touchline, Classify640x480/touchline, 640, 480);
VISION_CASE(BM_Classify_baseline, Classify640x480/baseline, 640, 480);
VISION_CASE(BM_Pipeline_touchline, Pipeline320x240/touchline, 320, 240);
VISION_CASE(BM_Pipeline_baseline, Pipeline320x240/baseline, 320, 240);
VISION_CASE(BM_Pipeline_touchline, Pipeline640x480/touchline, 640, 480);
VISION_CASE(BM_Pipeline_baseline, Pipeline640x480/baseline, 640, 480);
VISION_CASE(BM_Pipeline_touchline, Pipeline1280x720/touchline, 1280, 720);
VISION_CASE(BM_Pipeline_baseline, Pipeline1280x720/baseline, 1280, 720);

// One core: OpenCV's own threads off, so both sides run on one.
int main(int argc, char** argv) {
  cv::setNumThreads(0);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
