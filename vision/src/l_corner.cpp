#include "touchline/vision/l_corner.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <utility>
#include <vector>

namespace touchline::vision {

namespace {

constexpr double kMinDensity = 0.7;  // centre points per pixel along a line
constexpr int kThetaSteps = 360;     // the Hough transform's angles over half a turn: 0.5 degree
constexpr double kTakenPx = 1.5;     // a found line's points this near it leave the votes

struct Point2 {
  double x = 0.0, y = 0.0;
  Point2 operator-(const Point2& o) const { return {x - o.x, y - o.y}; }
  Point2 operator+(const Point2& o) const { return {x + o.x, y + o.y}; }
  Point2 operator*(double k) const { return {x * k, y * k}; }
  double dot(const Point2& o) const { return x * o.x + y * o.y; }
};
Point2 operator*(double k, const Point2& p) { return p * k; }

struct Line {
  Point2 point, dir;  // a point on it and its unit direction
  double t_min = 0, t_max = 0;  // the extent of its points along dir
  std::size_t points = 0;       // how many centre points it has (0: none that count)
};

double distance_to(const Line& l, const Point2& p) {
  const Point2 d = p - l.point;
  return std::abs(d.x * l.dir.y - d.y * l.dir.x);
}

struct CentrePoint {
  std::int16_t u = 0, v = 0;
};

}  // namespace

struct LCornerDetector::Buffers {
  std::vector<std::uint8_t> centres;        // width x height: 1 at white runs' middles
  std::vector<CentrePoint> points;          // the centre points, room for every pixel
  std::vector<std::uint8_t> taken;          // per point: already a line's (out of the votes)
  std::vector<std::int32_t> votes;          // kThetaSteps x rho_bins
  std::vector<double> cos_theta, sin_theta;
  int rho_bins = 0;
  double rho_offset = 0.0;                  // rho + offset is the bin
  std::vector<std::pair<double, std::uint32_t>> along;  // scratch: a line's points by position
  std::vector<Line> lines;
};

namespace {

// Total least squares through the points of `along` in [first, last): the line's point (their
// mean) and direction (their covariance's principal axis). With `robust`, reweighted as
// Huber's: a point farther than kHuberPx from the line counts less (a crossing line's stub
// in the band would pull it off).
void fit(const std::vector<CentrePoint>& points, const std::vector<std::pair<double, std::uint32_t>>& along,
         std::size_t first, std::size_t last, Line& l, bool robust) {
  constexpr double kHuberPx = 1.345;
  for (int round = 0; round < (robust ? 4 : 1); ++round) {
    const auto weight = [&](const CentrePoint& c) {
      if (round == 0) return 1.0;
      const double r = distance_to(l, {static_cast<double>(c.u), static_cast<double>(c.v)});
      return r <= kHuberPx ? 1.0 : kHuberPx / r;
    };
    double sw = 0.0, mx = 0.0, my = 0.0;
    for (std::size_t k = first; k < last; ++k) {
      const CentrePoint& c = points[along[k].second];
      const double w = weight(c);
      sw += w;
      mx += w * c.u;
      my += w * c.v;
    }
    mx /= sw;
    my /= sw;
    double sxx = 0.0, sxy = 0.0, syy = 0.0;
    for (std::size_t k = first; k < last; ++k) {
      const CentrePoint& c = points[along[k].second];
      const double w = weight(c);
      const double dx = c.u - mx, dy = c.v - my;
      sxx += w * dx * dx;
      sxy += w * dx * dy;
      syy += w * dy * dy;
    }
    const double angle = 0.5 * std::atan2(2.0 * sxy, sxx - syy);
    l.point = {mx, my};
    l.dir = {std::cos(angle), std::sin(angle)};
  }
}

}  // namespace

LCornerDetector::LCornerDetector(int width, int height, LCornerConfig config)
    : width_(width), height_(height), config_(config), buffers_(std::make_unique<Buffers>()) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("L corners: the image needs a size");
  if (width > 32767 || height > 32767) throw std::invalid_argument("L corners: the image is too large");
  if (config.max_lines <= 0) throw std::invalid_argument("L corners: max_lines must be positive");
  auto& b = *buffers_;
  const auto pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  b.centres.assign(pixels, 0);
  b.points.resize(pixels);
  b.taken.resize(pixels);
  b.along.resize(pixels);
  const double diagonal = std::hypot(static_cast<double>(width), static_cast<double>(height));
  b.rho_offset = std::ceil(diagonal) + 1.0;
  b.rho_bins = 2 * static_cast<int>(b.rho_offset) + 1;
  b.votes.resize(static_cast<std::size_t>(kThetaSteps) * static_cast<std::size_t>(b.rho_bins));
  b.cos_theta.resize(kThetaSteps);
  b.sin_theta.resize(kThetaSteps);
  for (int k = 0; k < kThetaSteps; ++k) {
    const double theta = std::numbers::pi * k / kThetaSteps;
    b.cos_theta[static_cast<std::size_t>(k)] = std::cos(theta);
    b.sin_theta[static_cast<std::size_t>(k)] = std::sin(theta);
  }
  b.lines.reserve(static_cast<std::size_t>(config.max_lines));
}

LCornerDetector::~LCornerDetector() = default;

std::size_t LCornerDetector::find(const ClassImage& image, ColourClass line_class, std::span<LCorner> out) {
  if (image.width() != width_ || image.height() != height_) return 0;
  auto& b = *buffers_;
  std::fill(b.centres.begin(), b.centres.end(), std::uint8_t{0});
  const auto at = [&](int u, int v) -> std::uint8_t& {
    return b.centres[static_cast<std::size_t>(v) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(u)];
  };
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
      if (end - u <= config_.max_run_px && u > 0 && end < width_) at((u + end - 1) / 2, v) = 1;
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
      if (end - v <= config_.max_run_px && v > 0 && end < height_) at(u, (v + end - 1) / 2) = 1;
      v = end;
    }
  }
  std::size_t count = 0;
  for (int v = 0; v < height_; ++v) {
    for (int u = 0; u < width_; ++u) {
      if (at(u, v)) b.points[count++] = {static_cast<std::int16_t>(u), static_cast<std::int16_t>(v)};
    }
  }
  std::fill(b.taken.begin(), b.taken.begin() + static_cast<std::ptrdiff_t>(count), std::uint8_t{0});

  // Every centre point votes for the lines through it, at 0.5 degree and 1 pixel steps.
  std::fill(b.votes.begin(), b.votes.end(), 0);
  const auto vote = [&](const CentrePoint& p, int weight) {
    for (int k = 0; k < kThetaSteps; ++k) {
      const double rho = p.u * b.cos_theta[static_cast<std::size_t>(k)] + p.v * b.sin_theta[static_cast<std::size_t>(k)];
      const auto bin = static_cast<std::size_t>(std::lround(rho + b.rho_offset));
      b.votes[static_cast<std::size_t>(k) * static_cast<std::size_t>(b.rho_bins) + bin] += weight;
    }
  };
  for (std::size_t i = 0; i < count; ++i) vote(b.points[i], 1);

  // The strongest line, its points taken out of the votes, then the next. A line is the
  // centre points near the peak's line, refitted, in runs without a gap over max_gap_px: the
  // runs of at least min_segment_px make it (collinear runs with a gap between, like a T's
  // bar with no centres at the junction, make one line, as they should), its points all
  // those of its span, whichever line they went to before (a crossing's points are both
  // lines'). Only a line that is one takes its points out of the votes: a peak that makes
  // none (scattered points, a short run) only has its cell and the cells round it cleared,
  // so that it cannot take the points of a real line that crosses its band.
  b.lines.clear();
  const double band = config_.merge_distance_px;
  const double margin = config_.max_gap_px;
  const auto clear_round = [&](std::size_t k, std::size_t bin) {
    constexpr int kTheta = 4, kRho = 2;  // 2 degrees, 2 pixels either way
    for (int dk = -kTheta; dk <= kTheta; ++dk) {
      const int kk = static_cast<int>(k) + dk;
      if (kk < 0 || kk >= kThetaSteps) continue;
      for (int dr = -kRho; dr <= kRho; ++dr) {
        const int rr = static_cast<int>(bin) + dr;
        if (rr < 0 || rr >= b.rho_bins) continue;
        b.votes[static_cast<std::size_t>(kk) * static_cast<std::size_t>(b.rho_bins) + static_cast<std::size_t>(rr)] = 0;
      }
    }
  };
  const int max_peaks = 8 * config_.max_lines;  // lines and peaks that made none
  for (int peaks = 0; peaks < max_peaks && b.lines.size() < static_cast<std::size_t>(config_.max_lines); ++peaks) {
    const auto peak = std::max_element(b.votes.begin(), b.votes.end());
    if (*peak < config_.hough_threshold) break;
    const auto cell = static_cast<std::size_t>(peak - b.votes.begin());
    const std::size_t k = cell / static_cast<std::size_t>(b.rho_bins);
    const std::size_t bin = cell % static_cast<std::size_t>(b.rho_bins);
    const double rho = static_cast<double>(bin) - b.rho_offset;
    Line l;
    l.dir = {-b.sin_theta[k], b.cos_theta[k]};
    l.point = {rho * b.cos_theta[k], rho * b.sin_theta[k]};
    // The points in the band, twice: round the peak's line, then round their own fit.
    std::size_t n = 0;
    for (int pass = 0; pass < 2; ++pass) {
      n = 0;
      for (std::size_t i = 0; i < count; ++i) {
        const Point2 p{static_cast<double>(b.points[i].u), static_cast<double>(b.points[i].v)};
        if (distance_to(l, p) < band) b.along[n++] = {(p - l.point).dot(l.dir), static_cast<std::uint32_t>(i)};
      }
      if (n < 2) break;
      if (pass == 0) fit(b.points, b.along, 0, n, l, false);
    }
    std::sort(b.along.begin(), b.along.begin() + static_cast<std::ptrdiff_t>(n));
    // The span of the runs long enough: of those that follow each other with gaps of at
    // most twice end_tolerance_px (a T's bar across its junction), the group with the most
    // points. Runs farther along are another line that happens to lie on the same one in
    // the image, and keep their votes for a peak of their own.
    double first = 0.0, last = 0.0;
    bool any = false;
    {
      const double join = 2.0 * config_.end_tolerance_px;
      double g_first = 0.0, g_last = 0.0;
      std::size_t g_points = 0, best_points = 0;
      bool open = false;
      for (std::size_t s = 0; s <= n;) {
        std::size_t e = s + 1;
        while (e < n && b.along[e].first - b.along[e - 1].first <= config_.max_gap_px) ++e;
        const bool kept = s < n && b.along[e - 1].first - b.along[s].first >= config_.min_segment_px;
        if (open && (s == n || (kept && b.along[s].first - g_last > join))) {
          if (g_points > best_points) {
            best_points = g_points;
            first = g_first;
            last = g_last;
            any = true;
          }
          open = false;
        }
        if (s == n) break;
        if (kept) {
          if (!open) {
            g_first = b.along[s].first;
            g_points = 0;
            open = true;
          }
          g_last = b.along[e - 1].first;
          g_points += e - s;
        }
        s = e;
      }
    }
    std::size_t lo = 0, hi = 0;
    if (any) {
      while (lo < n && b.along[lo].first < first - margin) ++lo;
      hi = lo;
      while (hi < n && b.along[hi].first <= last + margin) ++hi;
    }
    if (hi - lo < 2) {
      clear_round(k, bin);
      continue;
    }
    fit(b.points, b.along, lo, hi, l, true);
    l.t_min = 1e18;
    l.t_max = -1e18;
    for (std::size_t j = lo; j < hi; ++j) {
      const CentrePoint& p = b.points[b.along[j].second];
      const double t = (Point2{static_cast<double>(p.u), static_cast<double>(p.v)} - l.point).dot(l.dir);
      l.t_min = std::min(l.t_min, t);
      l.t_max = std::max(l.t_max, t);
    }
    l.points = hi - lo;
    // A painted line leaves a centre point in about every row or column it crosses; a
    // line drawn through scattered points (a wide line's junction) does not.
    if (static_cast<double>(l.points) < kMinDensity * (l.t_max - l.t_min)) {
      clear_round(k, bin);
      continue;
    }
    // The same line again (from votes its points left within the band): not a second one.
    bool again = false;
    for (const Line& m : b.lines) {
      const double cross = std::abs(l.dir.x * m.dir.y - l.dir.y * m.dir.x);
      again = again || (std::asin(std::min(1.0, cross)) < config_.merge_angle_rad && distance_to(m, l.point) < band &&
                        std::abs((l.point - m.point).dot(m.dir)) < 0.5 * (m.t_max - m.t_min) + 0.5 * (l.t_max - l.t_min));
    }
    if (again) {
      clear_round(k, bin);
      continue;
    }
    // Out of the votes: the span's points on the line itself. Points of the band farther
    // off may be another line's that crosses or meets this one (an L's short arm beside a
    // thick line), and keep their votes.
    for (std::size_t j = lo; j < hi; ++j) {
      const std::uint32_t i = b.along[j].second;
      const Point2 p{static_cast<double>(b.points[i].u), static_cast<double>(b.points[i].v)};
      if (b.taken[i] || distance_to(l, p) > kTakenPx) continue;
      b.taken[i] = 1;
      vote(b.points[i], -1);
    }
    b.lines.push_back(l);
  }
  std::size_t n = 0;
  for (std::size_t i = 0; i < b.lines.size(); ++i) {
    for (std::size_t j = i + 1; j < b.lines.size(); ++j) {
      const Line &p = b.lines[i], &q = b.lines[j];
      if (p.points < 2 || q.points < 2) continue;
      const double cross = p.dir.x * q.dir.y - p.dir.y * q.dir.x;
      if (std::asin(std::min(1.0, std::abs(cross))) < config_.min_angle_rad) continue;
      // The crossing: p.point + s p.dir = q.point + r q.dir.
      const Point2 w = q.point - p.point;
      const double s = (w.x * q.dir.y - w.y * q.dir.x) / cross;
      const double r = (w.x * p.dir.y - w.y * p.dir.x) / cross;
      const Point2 x = p.point + s * p.dir;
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
          if (o == self || o == other || l.points < 2) continue;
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
        if (o == i || o == j || l.points < 2 || distance_to(l, x) > 2.0 * config_.merge_distance_px) continue;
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
