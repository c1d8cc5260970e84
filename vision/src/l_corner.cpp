#include "touchline/vision/l_corner.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

namespace touchline::vision {

namespace {

constexpr double kMinDensity = 0.7;  // centre points per pixel along a line

struct Line {
  cv::Point2d point, dir;  // a point on it and its unit direction
  double t_min = 0, t_max = 0;  // the extent of its points along dir
  std::vector<cv::Point> points;
};

double distance_to(const Line& l, const cv::Point2d& p) {
  const cv::Point2d d = p - l.point;
  return std::abs(d.x * l.dir.y - d.y * l.dir.x);
}

}  // namespace

struct LCornerDetector::Buffers {
  cv::Mat centres;  // CV_8U: 255 at white runs' middles
  std::vector<cv::Vec4i> segments;
  std::vector<Line> lines;
};

LCornerDetector::LCornerDetector(int width, int height, LCornerConfig config)
    : width_(width), height_(height), config_(config), buffers_(std::make_unique<Buffers>()) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("L corners: the image needs a size");
  buffers_->centres.create(height, width, CV_8U);
}

LCornerDetector::~LCornerDetector() = default;

std::size_t LCornerDetector::find(const ClassImage& image, ColourClass line_class, std::span<LCorner> out) {
  if (image.width() != width_ || image.height() != height_) return 0;
  auto& b = *buffers_;
  b.centres.setTo(0);
  // The middles of short runs across rows (points of lines steeper than 45 degrees or so)
  // and across columns (of flatter ones).
  for (int v = 0; v < height_; ++v) {
    const ColourClass* row = image.row(v);
    for (int u = 0; u < width_;) {
      if (row[u] != line_class) {
        ++u;
        continue;
      }
      int end = u;
      while (end < width_ && row[end] == line_class) ++end;
      if (end - u <= config_.max_run_px && u > 0 && end < width_) b.centres.at<std::uint8_t>(v, (u + end - 1) / 2) = 255;
      u = end;
    }
  }
  for (int u = 0; u < width_; ++u) {
    for (int v = 0; v < height_;) {
      if (image.at(u, v) != line_class) {
        ++v;
        continue;
      }
      int end = v;
      while (end < height_ && image.at(u, end) == line_class) ++end;
      if (end - v <= config_.max_run_px && v > 0 && end < height_) b.centres.at<std::uint8_t>((v + end - 1) / 2, u) = 255;
      v = end;
    }
  }
  b.segments.clear();
  cv::HoughLinesP(b.centres, b.segments, 1.0, std::numbers::pi / 360.0, config_.hough_threshold, config_.min_segment_px,
                  config_.max_gap_px);
  // Segments to lines: a segment joins the first line it lies along.
  b.lines.clear();
  for (const cv::Vec4i& s : b.segments) {
    const cv::Point2d a(s[0], s[1]), c(s[2], s[3]);
    cv::Point2d dir = c - a;
    const double len = std::hypot(dir.x, dir.y);
    if (len < 1.0) continue;
    dir /= len;
    bool joined = false;
    for (Line& l : b.lines) {
      const double cross = std::abs(dir.x * l.dir.y - dir.y * l.dir.x);
      if (std::asin(std::min(1.0, cross)) < config_.merge_angle_rad && distance_to(l, a) < config_.merge_distance_px &&
          distance_to(l, c) < config_.merge_distance_px) {
        // Its span along the line joins the line's.
        const double ta = (a - l.point).dot(l.dir), tc = (c - l.point).dot(l.dir);
        l.t_min = std::min({l.t_min, ta, tc});
        l.t_max = std::max({l.t_max, ta, tc});
        joined = true;
        break;
      }
    }
    if (!joined) b.lines.push_back({a, dir, 0.0, len, {}});
  }
  // Each line's points: the centre points near it; then the fit and its extent.
  std::vector<cv::Point> all;
  cv::findNonZero(b.centres, all);
  for (Line& l : b.lines) {
    // The centre points near the line and within its segments' span (a point of another
    // line that crosses this one is near it too, but elsewhere).
    const double margin = config_.max_gap_px;
    for (const cv::Point& p : all) {
      const double t = (cv::Point2d(p) - l.point).dot(l.dir);
      if (distance_to(l, p) < config_.merge_distance_px && t >= l.t_min - margin && t <= l.t_max + margin) {
        l.points.push_back(p);
      }
    }
    if (l.points.size() < 2) continue;
    cv::Vec4f fit;
    cv::fitLine(l.points, fit, cv::DIST_HUBER, 0, 0.01, 0.01);
    l.dir = {fit[0], fit[1]};
    l.point = {fit[2], fit[3]};
    l.t_min = 1e18;
    l.t_max = -1e18;
    for (const cv::Point& p : l.points) {
      const double t = (p.x - l.point.x) * l.dir.x + (p.y - l.point.y) * l.dir.y;
      l.t_min = std::min(l.t_min, t);
      l.t_max = std::max(l.t_max, t);
    }
    // A painted line leaves a centre point in about every row or column it crosses; a
    // line that Hough drew through scattered points (a wide line's junction) does not.
    const double extent = l.t_max - l.t_min;
    if (static_cast<double>(l.points.size()) < kMinDensity * extent) l.points.clear();
  }
  std::size_t n = 0;
  for (std::size_t i = 0; i < b.lines.size(); ++i) {
    for (std::size_t j = i + 1; j < b.lines.size(); ++j) {
      const Line &p = b.lines[i], &q = b.lines[j];
      if (p.points.size() < 2 || q.points.size() < 2) continue;
      const double cross = p.dir.x * q.dir.y - p.dir.y * q.dir.x;
      if (std::asin(std::min(1.0, std::abs(cross))) < config_.min_angle_rad) continue;
      // The crossing: p.point + s p.dir = q.point + r q.dir.
      const cv::Point2d w = q.point - p.point;
      const double s = (w.x * q.dir.y - w.y * q.dir.x) / cross;
      const double r = (w.x * p.dir.y - w.y * p.dir.x) / cross;
      const cv::Point2d x = p.point + s * p.dir;
      const double edge = config_.border_px;
      if (x.x < edge || x.y < edge || x.x > width_ - 1 - edge || x.y > height_ - 1 - edge) continue;
      // An L: each line's points lie on one side of the crossing and reach it.
      auto ends_at = [&](const Line& l, double t, double& arm, double& length) {
        const double tol = config_.end_tolerance_px;
        if (std::abs(l.t_max - t) <= tol && l.t_min < t - config_.min_arm_px) {
          arm = -1.0;  // the arm runs from the crossing towards -dir
          length = t - l.t_min;
          return true;
        }
        if (std::abs(l.t_min - t) <= tol && l.t_max > t + config_.min_arm_px) {
          arm = 1.0;
          length = l.t_max - t;
          return true;
        }
        return false;
      };
      double arm_p = 0, arm_q = 0, len_p = 0, len_q = 0;
      if (!ends_at(p, s, arm_p, len_p) || !ends_at(q, r, arm_q, len_q)) continue;
      // Another line along an arm's line that goes on past the crossing, on the side away
      // from the arm: the arm is half of a T's bar.
      auto continued = [&](const Line& arm_line, double arm_sign, std::size_t self, std::size_t other) {
        for (std::size_t o = 0; o < b.lines.size(); ++o) {
          const Line& l = b.lines[o];
          if (o == self || o == other || l.points.size() < 2) continue;
          const double c = std::abs(l.dir.x * arm_line.dir.y - l.dir.y * arm_line.dir.x);
          if (std::asin(std::min(1.0, c)) > 2.0 * config_.merge_angle_rad || distance_to(l, x) > 2.0 * config_.merge_distance_px) {
            continue;
          }
          // How far l's points reach past the crossing, away from the arm.
          const double sign = arm_sign * (l.dir.dot(arm_line.dir) >= 0 ? 1.0 : -1.0);
          const double t = (x - l.point).dot(l.dir);
          const double beyond = sign > 0 ? t - l.t_min : l.t_max - t;
          if (beyond > config_.end_tolerance_px) return true;
        }
        return false;
      };
      if (continued(p, arm_p, i, j) || continued(q, arm_q, j, i)) continue;
      // A crossing that lies on a third line running through it, both ways, is a junction of
      // that line (a T or an X: its short stubs can look like two arms).
      bool on_a_through_line = false;
      for (std::size_t o = 0; o < b.lines.size() && !on_a_through_line; ++o) {
        const Line& l = b.lines[o];
        if (o == i || o == j || l.points.size() < 2 || distance_to(l, x) > 2.0 * config_.merge_distance_px) continue;
        const double t = (x - l.point).dot(l.dir);
        on_a_through_line = t - l.t_min > config_.end_tolerance_px && l.t_max - t > config_.end_tolerance_px;
      }
      if (on_a_through_line) continue;
      const LCorner corner{{x.x, x.y},
                           {std::atan2(arm_p * p.dir.y, arm_p * p.dir.x), std::atan2(arm_q * q.dir.y, arm_q * q.dir.x)},
                           {len_p, len_q}};
      // Of two corners close together (a wide line's edges can make a second, short line
      // near the junction), the one with the longer arms.
      bool replaced = false, weaker = false;
      for (std::size_t m = 0; m < n; ++m) {
        if (std::hypot(out[m].position[0] - x.x, out[m].position[1] - x.y) >= config_.min_separation_px) continue;
        if (std::min(out[m].arm_px[0], out[m].arm_px[1]) < std::min(len_p, len_q)) {
          out[m] = corner;
          replaced = true;
        } else {
          weaker = true;
        }
        break;
      }
      if (replaced || weaker) continue;
      if (n == out.size()) return n;
      out[n++] = corner;
    }
  }
  return n;
}

}  // namespace touchline::vision
