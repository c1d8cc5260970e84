// Chessboard calibration on views the test renders itself: a planar 9x6 chessboard (25 mm
// squares) seen by a known 640x480 camera with known distortion from twelve poses, each
// pixel's colour found by tracing 4 x 4 rays per pixel (through the lens model's inverse)
// to the board's plane, so the images are anti-aliased as a real camera's. Then
// vision::calibrate_chessboard and the `touchline calibrate camera` command must recover
// the camera.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <sstream>
#include <system_error>
#include <unistd.h>
#include <sys/wait.h>

#include "touchline/vision/camera_calibration.hpp"
#include "touchline/vision/ibdms.hpp"
#include "touchline/vision/undistort_table.hpp"

namespace hal = touchline::hal;
namespace vision = touchline::vision;
namespace fs = std::filesystem;

namespace {

hal::CameraIntrinsics truth() {
  hal::CameraIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = 610.0;
  k.fy = 604.0;
  k.cx = 325.0;
  k.cy = 236.5;
  k.k1 = -0.22;
  k.k2 = 0.06;
  return k;
}

constexpr int kCols = 9, kRows = 6;
constexpr double kSquare = 0.025;

// The view of the board from a camera at rotation `rvec` (Rodrigues) with the board's
// centre at `centre` in the camera frame.
vision::GreyImage render_board(const vision::UndistortTable& lens, cv::Vec3d rvec, cv::Vec3d centre) {
  const auto& k = lens.camera();
  cv::Matx33d r;
  cv::Rodrigues(rvec, r);
  const cv::Vec3d board_centre((kCols - 1) * kSquare / 2.0, (kRows - 1) * kSquare / 2.0, 0.0);
  const cv::Vec3d t = centre - r * board_centre;
  const cv::Matx33d rt = r.t();
  const cv::Vec3d rt_t = rt * t;
  vision::GreyImage img{k.width, k.height, std::vector<std::uint8_t>(static_cast<std::size_t>(k.width) * k.height)};
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      double sum = 0.0;
      for (int sy = 0; sy < 4; ++sy)
        for (int sx = 0; sx < 4; ++sx) {
          const auto ray = lens.ray({u - 0.375 + 0.25 * sx, v - 0.375 + 0.25 * sy});
          double value = 128.0;  // the room behind
          if (ray) {
            const cv::Vec3d d = rt * cv::Vec3d((*ray)[0], (*ray)[1], 1.0);  // in the board's frame
            if (std::abs(d[2]) > 1e-12) {
              const double s = rt_t[2] / d[2];  // X_board = s d - R^T t on the plane z = 0
              if (s > 0) {
                const double x = s * d[0] - rt_t[0], y = s * d[1] - rt_t[1];
                // Squares from one square before the first inner corner to one after the last;
                // a white margin of one square around them.
                const int i = static_cast<int>(std::floor(x / kSquare)), j = static_cast<int>(std::floor(y / kSquare));
                if (i >= -2 && i <= kCols && j >= -2 && j <= kRows) {
                  const bool margin = i == -2 || i == kCols || j == -2 || j == kRows;
                  value = margin || ((i + j) & 1) ? 225.0 : 25.0;
                }
              }
            }
          }
          sum += value;
        }
      img.pixels[static_cast<std::size_t>(v) * k.width + u] = static_cast<std::uint8_t>(std::lround(sum / 16.0));
    }
  return img;
}

fs::path make_views() {
  const fs::path dir = fs::temp_directory_path() / ("touchline-calib-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const vision::UndistortTable lens(truth(), 2);
  // Tilted both ways, near the image's corners and its centre, at 0.35 to 0.55 m.
  const std::vector<std::pair<cv::Vec3d, cv::Vec3d>> poses{
      {{0.0, 0.0, 0.0}, {0.0, 0.0, 0.40}},        {{0.35, 0.0, 0.0}, {0.0, 0.0, 0.45}},
      {{-0.35, 0.0, 0.05}, {0.0, 0.0, 0.45}},     {{0.0, 0.4, 0.0}, {0.0, 0.0, 0.45}},
      {{0.0, -0.4, -0.05}, {0.0, 0.0, 0.45}},     {{0.2, 0.25, 0.1}, {-0.10, -0.07, 0.42}},
      {{-0.2, 0.25, -0.1}, {0.10, -0.07, 0.42}},  {{0.2, -0.25, 0.0}, {-0.10, 0.07, 0.42}},
      {{-0.2, -0.25, 0.1}, {0.10, 0.07, 0.42}},   {{0.1, 0.1, 0.3}, {0.0, 0.0, 0.55}},
      {{0.3, 0.3, 0.0}, {0.05, 0.0, 0.38}},       {{-0.1, -0.3, -0.2}, {-0.05, 0.04, 0.50}}};
  for (std::size_t i = 0; i < poses.size(); ++i)
    vision::write_pgm(dir / ("view" + std::to_string(10 + i) + ".pgm"), render_board(lens, poses[i].first, poses[i].second));
  std::ofstream(dir / "notes.txt") << "not an image: ignored\n";
  return dir;
}

struct Views {
  fs::path dir = make_views();
  ~Views() {
    std::error_code ignored;
    fs::remove_all(dir, ignored);
  }
};

const fs::path& views() {
  static const Views v;
  return v.dir;
}

}  // namespace

TEST(CameraCalibration, RecoversTheCameraFromRenderedChessboards) {
  const auto pattern = vision::parse_pattern("chessboard:9x6", kSquare);
  const auto r = vision::calibrate_chessboard(views(), pattern);
  const auto k = truth();
  std::printf("calibration from %zu views (%zu skipped): fx %.2f fy %.2f cx %.2f cy %.2f k1 %.4f k2 %.4f, RMS %.4f px\n",
              r.used.size(), r.skipped.size(), r.camera.fx, r.camera.fy, r.camera.cx, r.camera.cy, r.camera.k1,
              r.camera.k2, r.rms_px);
  EXPECT_GE(r.used.size(), 10u);
  EXPECT_LT(r.rms_px, 0.5);
  EXPECT_NEAR(r.camera.fx, k.fx, 0.01 * k.fx);
  EXPECT_NEAR(r.camera.fy, k.fy, 0.01 * k.fy);
  EXPECT_NEAR(r.camera.cx, k.cx, 3.0);
  EXPECT_NEAR(r.camera.cy, k.cy, 3.0);
  EXPECT_NEAR(r.camera.k1, k.k1, 0.02);
  EXPECT_EQ(r.camera.width, 640);
  EXPECT_EQ(r.camera.height, 480);
}

TEST(CameraCalibration, CommandWritesACameraToml) {
  const fs::path out = views().parent_path() / ("touchline-camera-" + std::to_string(::getpid()) + ".toml");
  const std::string cmd = std::string(TOUCHLINE_BINARY) + " calibrate camera --images " + views().string() +
                          " --pattern chessboard:9x6 --square 0.025 --out " + out.string() + " > " + out.string() +
                          ".log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::stringstream log, toml;
  log << std::ifstream(out.string() + ".log").rdbuf();
  toml << std::ifstream(out).rdbuf();
  EXPECT_NE(log.str().find("RMS reprojection error"), std::string::npos) << log.str();
  EXPECT_NE(toml.str().find("[camera]"), std::string::npos);
  const auto fx_at = toml.str().find("\nfx = ");
  ASSERT_NE(fx_at, std::string::npos);
  EXPECT_NEAR(std::stod(toml.str().substr(fx_at + 6)), truth().fx, 0.01 * truth().fx);
  // What the command writes reads back as the camera a board's `calibration` names.
  const auto back = vision::read_camera_toml(out);
  EXPECT_EQ(back.width, 640);
  EXPECT_EQ(back.height, 480);
  EXPECT_NEAR(back.fx, truth().fx, 0.01 * truth().fx);
  EXPECT_NEAR(back.k1, truth().k1, 0.02);
  // A pattern the board does not have: no views, a clear error, exit status 1.
  const std::string bad = std::string(TOUCHLINE_BINARY) + " calibrate camera --images " + views().string() +
                          " --pattern chessboard:7x4 --square 0.025 --out " + out.string() + " > " + out.string() +
                          ".log 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(bad.c_str())), 1);
  std::stringstream bad_log;
  bad_log << std::ifstream(out.string() + ".log").rdbuf();
  EXPECT_NE(bad_log.str().find("at least 3 views"), std::string::npos) << bad_log.str();
  fs::remove(out);
  fs::remove(out.string() + ".log");
}

TEST(CameraCalibration, BadInputGetsClearErrors) {
  EXPECT_THROW(vision::parse_pattern("chessboard:9", 0.025), std::invalid_argument);
  EXPECT_THROW(vision::parse_pattern("circles:9x6", 0.025), std::invalid_argument);
  EXPECT_THROW(vision::parse_pattern("chessboard:9x6", 0.0), std::invalid_argument);
  const fs::path bad = fs::temp_directory_path() / ("touchline-bad-" + std::to_string(::getpid()) + ".pgm");
  std::ofstream(bad) << "P5\n10 10\n255\nshort";
  try {
    vision::read_pnm(bad);
    ADD_FAILURE() << "a short file was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos) << e.what();
  }
  std::ofstream(bad) << "P2\n10 10\n255\n0 0 0";
  EXPECT_THROW(vision::read_pnm(bad), std::runtime_error);
  fs::remove(bad);

  // A camera TOML: each fault named with its file and line.
  const fs::path cam = fs::temp_directory_path() / ("touchline-cam-" + std::to_string(::getpid()) + ".toml");
  const auto error_of = [&](const std::string& text) {
    std::ofstream(cam) << text;
    try {
      vision::read_camera_toml(cam);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_of("[lens]\nfx = 1.0\n"), cam.string() + ": no [camera] table (expected what `touchline calibrate camera` writes)");
  EXPECT_EQ(error_of("[camera]\nwidth = 320\nheight = 240\ncx = 160.0\ncy = 120.0\n"),
            cam.string() + ":1: [camera] has no fx (expected a number)");
  EXPECT_EQ(error_of("[camera]\nwidth = 320\nheight = 240\nfx = -3.0\ncx = 160.0\ncy = 120.0\n"),
            cam.string() + ":4: fx and fy: expected positive focal lengths in pixels, found -3.000000, -3.000000");
  EXPECT_NE(error_of("[camera]\nwidth = 320\nheight = 240\nfx = 300.0\ncx = 400.0\ncy = 120.0\n").find(":5: cx, cy: expected a principal point inside"),
            std::string::npos);
  EXPECT_NE(error_of("[camera\n").find("not valid TOML"), std::string::npos);
  fs::remove(cam);
}

// `touchline calibrate ibdms` on the AVBSLS paper's Tables 4 and 5 (turned into pixel
// lengths by eqs 8 and 9), against the library's answer; and a bad line's error.
TEST(IbdmsCommand, ThePapersTablesThroughTheCommand) {
  const fs::path dir = fs::temp_directory_path() / ("touchline-ibdms-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::vector<double> dh{46, 58, 69, 81, 94, 105, 116, 128, 139, 151, 165, 173, 182, 193, 204, 217, 231};
  const std::vector<double> dv{172, 180, 189, 195, 206, 218, 225, 232, 240, 248, 257,
                               267, 277, 288, 300, 313, 320, 327, 335, 343, 351, 360};
  {
    std::ofstream csv(dir / "samples.csv");
    csv << "distance_cm,f_h,f_v\n# AVBSLS Tables 4 and 5\n";
    for (std::size_t i = 0; i < dh.size(); ++i) csv << 30 + 10 * i << ',' << 320.0 * 20.0 / dh[i] << ",\n";
    for (std::size_t i = 0; i < dv.size(); ++i) csv << 190 + 10 * i << ",," << 240.0 * 60.0 / dv[i] << '\n';
  }
  const auto samples = vision::read_ibdms_samples(dir / "samples.csv");
  ASSERT_EQ(samples.horizontal.size(), dh.size());
  ASSERT_EQ(samples.vertical.size(), dv.size());
  const auto h = vision::ibdms_axis(samples.horizontal, 320, 20);
  const auto v = vision::ibdms_axis(samples.vertical, 240, 60);
  const std::string run = std::string(TOUCHLINE_BINARY) + " calibrate ibdms --samples " + (dir / "samples.csv").string() +
                          " --out " + (dir / "ibdms.toml").string() + " > " + (dir / "log").string() + " 2>&1";
  ASSERT_EQ(std::system(run.c_str()), 0);
  std::stringstream toml;
  toml << std::ifstream(dir / "ibdms.toml").rdbuf();
  auto value = [&](const std::string& key) {
    const auto at = toml.str().find("\n" + key + " = ");
    EXPECT_NE(at, std::string::npos) << key;
    return at == std::string::npos ? 0.0 : std::stod(toml.str().substr(at + key.size() + 4));
  };
  EXPECT_NEAR(value("cot_half_theta_h"), h.cot_half_angle, 1e-4);
  EXPECT_NEAR(value("cot_half_theta_v"), v.cot_half_angle, 1e-4);
  EXPECT_NEAR(value("d_op_cm"), (h.d_op_cm + v.d_op_cm) / 2.0, 1e-3);  // eq 7

  std::ofstream(dir / "bad.csv") << "distance_cm,f_h,f_v\n100,50,\n150,abc,\n";
  const std::string bad = std::string(TOUCHLINE_BINARY) + " calibrate ibdms --samples " + (dir / "bad.csv").string() +
                          " > " + (dir / "log").string() + " 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(bad.c_str())), 1);
  std::stringstream log;
  log << std::ifstream(dir / "log").rdbuf();
  EXPECT_NE(log.str().find("bad.csv:3: expected a positive number, found 'abc'"), std::string::npos) << log.str();
  fs::remove_all(dir);
}
