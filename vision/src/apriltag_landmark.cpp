#include "touchline/vision/apriltag_landmark.hpp"

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
}

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <stdexcept>
#include <string>

namespace touchline::vision {

struct AprilTagReader::Detector {
  apriltag_family_t* family = nullptr;
  apriltag_detector_t* detector = nullptr;
  ~Detector() {
    if (detector != nullptr) apriltag_detector_destroy(detector);
    if (family != nullptr) tag36h11_destroy(family);
  }
};

AprilTagReader::AprilTagReader(AprilTagConfig config, hal::CameraIntrinsics intrinsics)
    : config_(config), k_(intrinsics), detector_(std::make_unique<Detector>()) {
  if (!(config.tag_size_m > 0.0) || !std::isfinite(config.tag_size_m)) {
    throw std::invalid_argument("AprilTag reader: tag_size_m must be positive, got " + std::to_string(config.tag_size_m));
  }
  if (k_.width <= 0 || k_.height <= 0 || !(k_.fx > 0.0) || !(k_.fy > 0.0)) {
    throw std::invalid_argument("AprilTag reader: camera intrinsics need a size and positive focal lengths");
  }
  if (config.max_hamming < 0 || config.max_hamming > 3) {
    throw std::invalid_argument("AprilTag reader: max_hamming must be 0..3, got " + std::to_string(config.max_hamming));
  }
  luma_.assign(static_cast<std::size_t>(k_.width) * static_cast<std::size_t>(k_.height), 0);
  detector_->family = tag36h11_create();
  detector_->detector = apriltag_detector_create();
  apriltag_detector_add_family_bits(detector_->detector, detector_->family, config.max_hamming);
  detector_->detector->quad_decimate = config.decimate;
  detector_->detector->nthreads = config.threads;
  detector_->detector->refine_edges = true;
}

AprilTagReader::~AprilTagReader() = default;

std::size_t AprilTagReader::read(const hal::FrameView& frame, std::span<AprilTagLandmark> out) {
  const bool yuyv = frame.pixel_format == hal::PixelFormat::yuyv;
  const std::size_t bpp = bytes_per_pixel(frame.pixel_format);
  const bool fits = static_cast<int>(frame.width) == k_.width && static_cast<int>(frame.height) == k_.height &&
                    frame.stride_bytes >= frame.width * bpp &&
                    frame.data.size() >= static_cast<std::size_t>(frame.height - 1) * frame.stride_bytes + frame.width * bpp;
  if (!(yuyv || frame.pixel_format == hal::PixelFormat::grey) || !fits) {
    ++unreadable_frames_;
    return 0;
  }
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(frame.data.data());
  const std::size_t step = yuyv ? 2 : 1;
  for (int v = 0; v < k_.height; ++v) {
    const std::uint8_t* row = bytes + static_cast<std::size_t>(v) * frame.stride_bytes;
    std::uint8_t* dst = luma_.data() + static_cast<std::size_t>(v) * k_.width;
    for (int u = 0; u < k_.width; ++u) dst[u] = row[static_cast<std::size_t>(u) * step];
  }
  image_u8_t image{k_.width, k_.height, k_.width, luma_.data()};
  zarray_t* detections = apriltag_detector_detect(detector_->detector, &image);

  const cv::Matx33d camera(k_.fx, 0.0, k_.cx, 0.0, k_.fy, k_.cy, 0.0, 0.0, 1.0);
  // OpenCV's order: k1, k2, p1, p2, k3 (hal::CameraIntrinsics holds the same model).
  const cv::Mat distortion = (cv::Mat_<double>(1, 5) << k_.k1, k_.k2, k_.p1, k_.p2, k_.k3);
  const double h = config_.tag_size_m / 2.0;
  // The order IPPE_SQUARE requires, in the tag's frame (x right, y up, z out of the face):
  // top-left, top-right, bottom-right, bottom-left.
  const std::vector<cv::Point3d> object{{-h, h, 0.0}, {h, h, 0.0}, {h, -h, 0.0}, {-h, -h, 0.0}};
  std::size_t n = 0;
  for (int i = 0; i < zarray_size(detections) && n < out.size(); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(detections, i, &d);
    AprilTagLandmark& l = out[n];
    l.id = d->id;
    l.hamming = d->hamming;
    l.decision_margin = d->decision_margin;
    // libapriltag puts pixel (0, 0)'s centre at (0.5, 0.5); touchline (hal::CameraIntrinsics,
    // OpenCV) at (0, 0). Measured on drawn tags: without this shift every corner is half a
    // pixel off along both axes.
    for (std::size_t c = 0; c < 4; ++c) l.corners[c] = {d->p[c][0] - 0.5, d->p[c][1] - 0.5};
    l.center = {d->c[0] - 0.5, d->c[1] - 0.5};
    // apriltag's corners go bottom-left, bottom-right, top-right, top-left.
    std::vector<cv::Point2d> image_points;
    for (const std::size_t c : {3u, 2u, 1u, 0u}) image_points.emplace_back(l.corners[c][0], l.corners[c][1]);
    cv::Vec3d rvec, tvec;
    if (!cv::solvePnP(object, image_points, camera, distortion, rvec, tvec, false, cv::SOLVEPNP_IPPE_SQUARE)) continue;
    cv::solvePnPRefineLM(object, image_points, camera, distortion, rvec, tvec);
    std::vector<cv::Point2d> reprojected;
    cv::projectPoints(object, rvec, tvec, camera, distortion, reprojected);
    double sq = 0.0;
    for (std::size_t c = 0; c < 4; ++c) {
      const cv::Point2d e = reprojected[c] - image_points[c];
      sq += e.dot(e);
    }
    l.reprojection_px = std::sqrt(sq / 4.0);
    cv::Matx33d r;
    cv::Rodrigues(rvec, r);
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) l.rotation[a][b] = r(a, b);
    }
    l.translation_m = {tvec[0], tvec[1], tvec[2]};
    l.capture_time = frame.capture_time;
    ++n;
  }
  apriltag_detections_destroy(detections);
  return n;
}

}  // namespace touchline::vision
