// Reading QR landmarks: zxing-cpp (what vision::QrLandmarkReader uses) against OpenCV's
// cv::QRCodeDetector, on the same rendered YUYV frames of the SanBot front camera's
// 1280 x 1024 (60 degree lens chosen; a 0.165 m code on a wall, 0.3 m right of the axis, its
// 43-byte payload a version-4 code; sensor noise of 2 levels). Pairs in the same run:
//   Qr1m5/touchline      QrLandmarkReader on the whole frame, the code 1.5 m away
//   Qr1m5/baseline       cv::QRCodeDetector::detect on the same frame's luma
//   Qr3m/touchline       the same at 3 m (the far end)
//   Qr3m/baseline
//   QrRoi3m/touchline    QrLandmarkReader in the 16 degree column the bearing gives
//   QrRoi3m/baseline     cv::QRCodeDetector on the same column
// Debian 12's OpenCV 4.6 is built without quirc: its QRCodeDetector locates codes but its
// decode() returns nothing ("Library QUIRC is not linked"). The baseline therefore times
// detect() alone, a lower bound on what reading with OpenCV would cost, and tries one
// detectAndDecode() before the loop to report whether this OpenCV can decode at all.
// Counters per iteration: `read` (zxing-cpp: landmarks read), `found` (OpenCV: a code's
// four corners located) and `opencv_decodes` (1 when OpenCV's one decode gave the text).
// The OpenCV way includes taking the luma out of YUYV (cv::cvtColor), which it needs and
// zxing-cpp does not.

#include <benchmark/benchmark.h>

#include <numbers>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "../vision/qr_frames.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/vision/qr_landmark.hpp"

namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
namespace field = touchline::field;
namespace vision = touchline::vision;

namespace {

const hal::CameraIntrinsics kLens = hal::CameraIntrinsics::from_fov(1280, 1024, hal::deg_to_rad(60.0));

// The code `distance` ahead and 0.3 m to the right; returns the frame and the code's bearing.
touchline::test::YuyvFrame frame_at(double distance) {
  field::Field f;
  f.length_m = 20.0;
  f.width_m = 20.0;
  f.walls.push_back({{distance + 0.01, -5.0}, {distance + 0.01, 5.0}, 2.0, {200, 200, 200}});
  const vision::LandmarkPayload p{7, distance, -0.3, std::numbers::pi, 0.165};
  f.coded_landmarks.push_back({"L7", vision::format_payload(p), {distance, -0.3, 0.3}, std::numbers::pi, 0.165});
  mocks::SceneRenderer r(f, kLens);
  std::vector<std::uint8_t> rgb(1280 * 1024 * 3);
  mocks::SceneBall no_ball;
  no_ball.visible = false;
  r.render(mocks::camera_pose({0.0, 0.0, 0.0}, {0.0, 0.3}, 0.0, 0.0), no_ball, rgb);
  return touchline::test::to_yuyv(rgb, 1280, 1024, 2.0, 1);
}

std::optional<vision::ImageRegion> region_at(double distance) {
  return vision::region_for_bearing(kLens, std::atan2(-0.3, distance), hal::deg_to_rad(8.0));
}

void touchline_case(benchmark::State& state, double distance, bool roi) {
  const auto frame = frame_at(distance);
  const auto region = roi ? region_at(distance) : std::nullopt;
  vision::QrLandmarkReader reader({});
  std::array<vision::QrLandmark, 4> out;
  double read = 0;
  for (auto _ : state) {
    read += static_cast<double>(reader.read(frame.view(), out, region));
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["read"] = benchmark::Counter(read, benchmark::Counter::kAvgIterations);
}

void baseline_case(benchmark::State& state, double distance, bool roi) {
  const auto frame = frame_at(distance);
  const auto region = roi ? region_at(distance) : std::nullopt;
  const cv::Mat yuyv(1024, 1280, CV_8UC2, const_cast<std::byte*>(frame.bytes.data()));
  const cv::Rect rect = region ? cv::Rect(region->left, region->top, region->width, region->height)
                               : cv::Rect(0, 0, 1280, 1024);
  cv::QRCodeDetector detector;
  cv::Mat grey;
  cv::cvtColor(yuyv(rect), grey, cv::COLOR_YUV2GRAY_YUYV);
  const bool decodes = !detector.detectAndDecode(grey).empty();
  double found = 0;
  for (auto _ : state) {
    cv::cvtColor(yuyv(rect), grey, cv::COLOR_YUV2GRAY_YUYV);
    std::vector<cv::Point2f> corners;
    found += detector.detect(grey, corners) && corners.size() == 4 ? 1.0 : 0.0;
    benchmark::DoNotOptimize(corners.data());
  }
  state.counters["opencv_decodes"] = decodes ? 1.0 : 0.0;
  state.counters["found"] = benchmark::Counter(found, benchmark::Counter::kAvgIterations);
}

void BM_Qr1m5_touchline(benchmark::State& s) { touchline_case(s, 1.5, false); }
void BM_Qr1m5_baseline(benchmark::State& s) { baseline_case(s, 1.5, false); }
void BM_Qr3m_touchline(benchmark::State& s) { touchline_case(s, 3.0, false); }
void BM_Qr3m_baseline(benchmark::State& s) { baseline_case(s, 3.0, false); }
void BM_QrRoi3m_touchline(benchmark::State& s) { touchline_case(s, 3.0, true); }
void BM_QrRoi3m_baseline(benchmark::State& s) { baseline_case(s, 3.0, true); }

}  // namespace

BENCHMARK(BM_Qr1m5_touchline)->Name("Qr1m5/touchline")->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Qr1m5_baseline)->Name("Qr1m5/baseline")->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Qr3m_touchline)->Name("Qr3m/touchline")->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Qr3m_baseline)->Name("Qr3m/baseline")->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_QrRoi3m_touchline)->Name("QrRoi3m/touchline")->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_QrRoi3m_baseline)->Name("QrRoi3m/baseline")->UseRealTime()->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
