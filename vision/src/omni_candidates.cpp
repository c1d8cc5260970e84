#include "touchline/vision/omni_candidates.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace touchline::vision {

namespace {
constexpr int kMergeGapPx = 2;  // columns between two pieces of one code
}  // namespace

struct OmniCandidateFinder::Buffers {
  cv::Mat map_x, map_y;  // CV_32F, H x (W + 2 W_d)
  cv::Mat grey;          // the frame's luma
  cv::Mat panorama, eroded, edges, kernel;
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Rect> rects;
};

OmniCandidateFinder::OmniCandidateFinder(const hal::OmniIntrinsics& k, OmniCandidateConfig config)
    : k_(k), config_(config), buffers_(std::make_unique<Buffers>()) {
  const double r1 = k.inner_radius_px, r2 = k.outer_radius_px;
  if (!(r2 > r1) || r1 < 0.0 || k.cx - r2 < -1.0 || k.cy - r2 < -1.0 || k.cx + r2 > k.width + 1.0 ||
      k.cy + r2 > k.height + 1.0) {
    throw std::invalid_argument("omnidirectional candidates: the mirror's ring (radii " + std::to_string(r1) + " to " +
                                std::to_string(r2) + " px) is empty or outside the " + std::to_string(k.width) + " x " +
                                std::to_string(k.height) + " image");
  }
  // Eq. (5): H = R2 - R1, W = 2 pi (H / 2).
  height_ = static_cast<int>(std::lround(r2 - r1));
  width_ = static_cast<int>(std::lround(2.0 * std::numbers::pi * height_ / 2.0));
  if (config.duplicated_columns < 0 || config.duplicated_columns > width_ / 2) {
    throw std::invalid_argument("omnidirectional candidates: duplicated_columns must be 0.." + std::to_string(width_ / 2));
  }
  const int wd = config.duplicated_columns, wide = width_ + 2 * wd;
  auto& b = *buffers_;
  b.map_x.create(height_, wide, CV_32F);
  b.map_y.create(height_, wide, CV_32F);
  // Listing 1 (its loop is garbled in the text; reconstructed from the geometry): column x
  // is the angle theta = 2 pi x / W, measured from the image's down direction towards its
  // right, so that the heading (the image's up) is at the middle, x = W / 2; row y goes from
  // the outer radius (row 0) to the inner one. The extension is the same map continued:
  // extended column c is panorama column c - W_d, modulo W.
  for (int y = 0; y < height_; ++y) {
    const double r = r2 - (static_cast<double>(y) / height_) * (r2 - r1);
    for (int c = 0; c < wide; ++c) {
      const double theta = 2.0 * std::numbers::pi * static_cast<double>(c - wd) / width_;
      b.map_x.at<float>(y, c) = static_cast<float>(k.cx + r * std::sin(theta));
      b.map_y.at<float>(y, c) = static_cast<float>(k.cy + r * std::cos(theta));
    }
  }
  b.grey.create(k.height, k.width, CV_8U);
  b.panorama.create(height_, wide, CV_8U);
  b.eroded.create(height_, wide, CV_8U);
  b.edges.create(height_, wide, CV_8U);
  b.kernel = cv::getStructuringElement(cv::MORPH_RECT, {std::max(1, config.erosion_px), std::max(1, config.erosion_px)});
}

OmniCandidateFinder::~OmniCandidateFinder() = default;

const std::uint8_t* OmniCandidateFinder::panorama() const { return buffers_->panorama.ptr<std::uint8_t>(0); }

double OmniCandidateFinder::bearing_of_column(double column) const {
  // Eq. (6): alpha_absolute = x_s 360 / W; alpha_relative = alpha_absolute - (W + 2 W_d) 360 / (2 W),
  // i.e. the angle from the extended panorama's middle (the heading), clockwise; brought
  // into (-180, 180] (the paper's case split has a typo: both conditions read 180). Ours is
  // counter-clockwise: the sign flips.
  const double wide = width_ + 2.0 * config_.duplicated_columns;
  double clockwise = (column - wide / 2.0) * 2.0 * std::numbers::pi / width_;
  clockwise = std::remainder(clockwise, 2.0 * std::numbers::pi);
  double bearing = -clockwise;
  if (bearing <= -std::numbers::pi) bearing += 2.0 * std::numbers::pi;
  return bearing;
}

std::size_t OmniCandidateFinder::find(const hal::FrameView& frame, std::span<OmniCandidate> out) {
  const bool yuyv = frame.pixel_format == hal::PixelFormat::yuyv;
  const std::size_t bpp = bytes_per_pixel(frame.pixel_format);
  const bool fits = static_cast<int>(frame.width) == k_.width && static_cast<int>(frame.height) == k_.height &&
                    frame.stride_bytes >= frame.width * bpp &&
                    frame.data.size() >= static_cast<std::size_t>(frame.height - 1) * frame.stride_bytes + frame.width * bpp;
  if (!(yuyv || frame.pixel_format == hal::PixelFormat::grey) || !fits) {
    ++unreadable_frames_;
    return 0;
  }
  auto& b = *buffers_;
  const cv::Mat src(k_.height, k_.width, yuyv ? CV_8UC2 : CV_8U, const_cast<std::byte*>(frame.data.data()),
                    frame.stride_bytes);
  if (yuyv) {
    cv::extractChannel(src, b.grey, 0);  // the Y bytes
  } else {
    src.copyTo(b.grey);
  }
  cv::remap(b.grey, b.panorama, b.map_x, b.map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  // Erosion spreads the dark (the codes' modules) and removes specks of noise.
  cv::erode(b.panorama, b.eroded, b.kernel);
  cv::Canny(b.eroded, b.edges, config_.canny_low, config_.canny_high);
  b.contours.clear();
  cv::findContours(b.edges, b.contours, cv::RETR_LIST, cv::CHAIN_APPROX_SIMPLE);
  b.rects.clear();
  for (const auto& c : b.contours) {
    const cv::Rect r = cv::boundingRect(c);
    if (r.width < config_.min_width_px || r.height < config_.min_height_px || r.width > config_.max_width_px) continue;
    // Codes hang below the mirror, so below the horizon (the panorama's top row): an outline
    // the top row cuts is a wall's edge or a door. (A near code reaches below the ring's
    // inner edge, the panorama's bottom, and stays.)
    if (r.y <= 0) continue;
    // A rectangle: the closed outline fills most of its bounding box.
    std::vector<cv::Point> hull;
    cv::convexHull(c, hull);
    if (cv::contourArea(hull) < config_.min_fill * r.area()) continue;
    b.rects.push_back(r);
  }
  // Nested rectangles go: one inside another is part of the same landmark.
  std::size_t kept = 0;
  for (std::size_t i = 0; i < b.rects.size(); ++i) {
    const cv::Rect& r = b.rects[i];
    bool nested = false;
    for (std::size_t j = 0; j < b.rects.size() && !nested; ++j) {
      if (i == j) continue;
      const cv::Rect& o = b.rects[j];
      nested = (r & o) == r && (r != o || j < i);  // of two equal ones, keep the first
    }
    if (!nested) b.rects[kept++] = r;
  }
  b.rects.resize(kept);
  // Not in the paper: its landmarks have a thick black frame that closes one rectangle
  // around the code; these codes have none, and a code's modules, a pixel or two wide in
  // the panorama, break into several outlines above one another. Rectangles that share
  // columns are one candidate (two landmarks at one bearing, one above the other, become one).
  std::sort(b.rects.begin(), b.rects.end(), [](const cv::Rect& a, const cv::Rect& c) { return a.x < c.x; });
  kept = 0;
  for (const cv::Rect& r : b.rects) {
    if (kept > 0 && r.x <= b.rects[kept - 1].x + b.rects[kept - 1].width + kMergeGapPx) {
      b.rects[kept - 1] |= r;
    } else {
      b.rects[kept++] = r;
    }
  }
  b.rects.resize(kept);
  std::size_t n = 0;
  const int wd = config_.duplicated_columns;
  for (const cv::Rect& r : b.rects) {
    // Seen twice, once in the panorama and once in a duplicated end: keep the copy whose
    // centre lies in the panorama proper.
    const double centre = r.x + r.width / 2.0;
    if (centre < wd || centre >= wd + width_) continue;
    if (n == out.size()) break;
    out[n++] = {r.x, r.y, r.width, r.height, bearing_of_column(centre)};
  }
  return n;
}

const OmniCandidate* nearest_candidate(const OmniCandidatePercepts& p) {
  const OmniCandidate* best = nullptr;
  for (std::size_t i = 0; i < p.count && i < p.candidates.size(); ++i) {
    if (best == nullptr || std::abs(p.candidates[i].bearing_rad) < std::abs(best->bearing_rad)) best = &p.candidates[i];
  }
  return best;
}

}  // namespace touchline::vision
