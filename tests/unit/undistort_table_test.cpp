// The lens model's inverse for feature points through a table (vision/undistort_table),
// against OpenCV's cv::undistortPoints on the same coefficients, and hal's forward model
// against cv::projectPoints.

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <random>
#include <vector>

#include "heap_counter.hpp"
#include "touchline/hal/camera_model.hpp"
#include "touchline/vision/undistort_table.hpp"

namespace hal = touchline::hal;
namespace vision = touchline::vision;

namespace {

// A 640x480 webcam-like lens, with all five of OpenCV's coefficients.
hal::CameraIntrinsics webcam() {
  hal::CameraIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = 520.0;
  k.fy = 515.0;
  k.cx = 322.5;
  k.cy = 236.0;
  k.k1 = -0.28;
  k.k2 = 0.09;
  k.p1 = 0.0012;
  k.p2 = -0.0008;
  k.k3 = -0.012;
  return k;
}

cv::Matx33d camera_matrix(const hal::CameraIntrinsics& k) { return {k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1}; }
cv::Vec<double, 5> coefficients(const hal::CameraIntrinsics& k) { return {k.k1, k.k2, k.p1, k.p2, k.k3}; }

}  // namespace

TEST(CameraModel, ProjectMatchesOpenCV) {
  const auto k = webcam();
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> xy(-0.6, 0.6), z(0.5, 4.0);
  std::vector<cv::Point3d> points;
  for (int i = 0; i < 500; ++i) {
    const double depth = z(rng);
    points.push_back({xy(rng) * depth, xy(rng) * depth * 0.75, depth});
  }
  std::vector<cv::Point2d> cv_pixels;
  cv::projectPoints(points, cv::Vec3d{}, cv::Vec3d{}, camera_matrix(k), coefficients(k), cv_pixels);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto p = hal::project(k, {points[i].x, points[i].y, points[i].z});
    ASSERT_TRUE(p);
    EXPECT_NEAR((*p)[0], cv_pixels[i].x, 1e-9);
    EXPECT_NEAR((*p)[1], cv_pixels[i].y, 1e-9);
  }
}

TEST(UndistortTable, MatchesUndistortPointsWithinAFiftiethOfAPixel) {
  const auto k = webcam();
  const vision::UndistortTable table(k, 4);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-0.5, k.width - 0.5), v(-0.5, k.height - 0.5);
  std::vector<cv::Point2d> pixels;
  for (int i = 0; i < 20000; ++i) pixels.push_back({u(rng), v(rng)});
  for (double c : {-0.5, k.width - 0.5})  // the corners, where the distortion is strongest
    for (double r : {-0.5, k.height - 0.5}) pixels.push_back({c, r});
  std::vector<cv::Point2d> rays;
  cv::undistortPoints(pixels, rays, camera_matrix(k), coefficients(k), cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-14));
  double worst = 0.0;
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    const auto ray = table.ray({pixels[i].x, pixels[i].y});
    ASSERT_TRUE(ray);
    // The error as pixels of an ideal (undistorted) camera of the same focal length.
    const double e = std::hypot(((*ray)[0] - rays[i].x) * k.fx, ((*ray)[1] - rays[i].y) * k.fy);
    worst = std::max(worst, e);
    // And the ray reprojects onto the pixel.
    const auto back = hal::project(k, {(*ray)[0], (*ray)[1], 1.0});
    EXPECT_NEAR((*back)[0], pixels[i].x, 0.05);
    EXPECT_NEAR((*back)[1], pixels[i].y, 0.05);
  }
  std::printf("undistort table, step 4 px (%zu nodes): worst error against cv::undistortPoints %.4f px\n",
              table.nodes(), worst);
  EXPECT_LT(worst, 0.05);
  // A coarse table is measurably worse: the test can tell a bad table.
  const vision::UndistortTable coarse(k, 64);
  double coarse_worst = 0.0;
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    const auto ray = coarse.ray({pixels[i].x, pixels[i].y});
    coarse_worst = std::max(coarse_worst, std::hypot(((*ray)[0] - rays[i].x) * k.fx, ((*ray)[1] - rays[i].y) * k.fy));
  }
  EXPECT_GT(coarse_worst, 0.5);
}

TEST(UndistortTable, LookupsDoNotAllocateAndOutsideIsNothing) {
  const vision::UndistortTable table(webcam());
  double sum = 0.0;
  const auto before = touchline::testing::heap_allocations();
  for (int i = 0; i < 10000; ++i) {
    const auto ray = table.ray({static_cast<double>(i % 640), static_cast<double>(i % 480)});
    sum += ray ? (*ray)[0] : 0.0;
  }
  EXPECT_EQ(touchline::testing::heap_allocations(), before);
  EXPECT_TRUE(std::isfinite(sum));
  EXPECT_FALSE(table.ray({-0.6, 10.0}));
  EXPECT_FALSE(table.ray({10.0, 479.6}));
  EXPECT_TRUE(table.ray({639.5, 479.5}));
  // The image centre of a distortion-free camera is the optical axis.
  const auto plain = hal::CameraIntrinsics::from_fov(320, 240, 1.0);
  const vision::UndistortTable flat(plain);
  const auto axis = flat.ray({plain.cx, plain.cy});
  EXPECT_NEAR((*axis)[0], 0.0, 1e-7);
  EXPECT_NEAR((*axis)[1], 0.0, 1e-7);
}

TEST(UndistortTable, RejectsAModelThatFolds) {
  auto k = webcam();
  k.k1 = -1.5;  // so strong that the image's corners have no ray
  k.k2 = 0.0;
  k.k3 = 0.0;
  EXPECT_THROW(vision::UndistortTable{k}, std::invalid_argument);
  hal::CameraIntrinsics empty;
  EXPECT_THROW(vision::UndistortTable{empty}, std::invalid_argument);
  EXPECT_THROW(vision::UndistortTable(webcam(), 0), std::invalid_argument);
}
