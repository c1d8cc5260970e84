#include "touchline/vision/pole_detector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace touchline::vision {

namespace {
constexpr int kMaxRuns = 64;  // runs of pole colours kept per column; more is clutter

struct Run {
  ColourClass c = kUnknown;
  int start = 0;
  int end = 0;  // inclusive
};

// Least-squares line x = a + b y through the finite values of xs (indexed by y - y0).
bool fit_line(const std::vector<double>& xs, int from, int to, int y0, double& a, double& b) {
  double n = 0, sy = 0, sx = 0, syy = 0, sxy = 0;
  for (int i = from; i <= to; ++i) {
    const double x = xs[static_cast<std::size_t>(i)];
    if (!std::isfinite(x)) continue;
    const double y = static_cast<double>(y0 + i);
    n += 1;
    sy += y;
    sx += x;
    syy += y * y;
    sxy += x * y;
  }
  if (n < 1) return false;
  const double den = n * syy - sy * sy;
  if (n < 2 || std::abs(den) < 1e-9) {  // one row: a vertical side through it
    a = sx / n;
    b = 0.0;
    return true;
  }
  b = (n * sxy - sx * sy) / den;
  a = (sx - b * sy) / n;
  return true;
}
}  // namespace

PoleDetector::PoleDetector(std::span<const ColourClass> segments, int width, int height, PoleDetectorConfig config)
    : width_(width), height_(height), config_(config) {
  if (segments.empty()) throw std::invalid_argument("pole detector: the pole has no segments");
  if (width <= 0 || height <= 0)
    throw std::invalid_argument("pole detector: frame size " + std::to_string(width) + "x" + std::to_string(height) +
                                " is not positive");
  if (config.min_run_px < 1 || config.max_gap_px < 0 || config.min_columns < 1 || config.edge_margin_px < 0 ||
      config.vertical_margin_px < 0 || !(config.cap_fraction >= 0.0 && config.cap_fraction < 0.5) ||
      config.luma_search_px < 0 || config.min_luma_step < 1)
    throw std::invalid_argument(
        "pole detector: configuration out of range (expected min_run_px >= 1, max_gap_px >= 0, min_columns >= 1, "
        "margins >= 0, 0 <= cap_fraction < 0.5, luma_search_px >= 0, min_luma_step >= 1)");
  for (auto it = segments.rbegin(); it != segments.rend(); ++it) {
    if (*it == kUnknown || *it >= colour_class_count())
      throw std::invalid_argument("pole detector: segment class " + std::to_string(*it) + " is not a colour class");
    top_to_bottom_.push_back(*it);
    member_[*it] = 1;
  }
  columns_.resize(static_cast<std::size_t>(width));
  left_.resize(static_cast<std::size_t>(height));
  right_.resize(static_cast<std::size_t>(height));
}

std::vector<ColourClass> PoleDetector::segment_classes(const field::Pole& pole) {
  std::vector<ColourClass> out;
  for (const auto& name : pole.segment_names) {
    const auto c = colour_class_named(name);
    if (!c) throw std::invalid_argument("pole '" + pole.id + "': no colour class for segment colour '" + name + "'");
    out.push_back(*c);
  }
  if (out.empty()) throw std::invalid_argument("pole '" + pole.id + "': no named segments");
  return out;
}

PoleDetector::ColumnHit PoleDetector::scan_column(const ClassImage& image, int u) const {
  std::array<Run, kMaxRuns> runs{};
  int count = 0;
  // Maximal runs of one pole colour, short runs dropped, and two runs of the same colour
  // split only by a short gap (a noisy pixel) joined.
  auto keep = [&](const Run& r) {
    if (r.end - r.start + 1 < config_.min_run_px) return;
    if (count > 0 && runs[count - 1].c == r.c && r.start - runs[count - 1].end - 1 <= config_.max_gap_px) {
      runs[count - 1].end = r.end;
      return;
    }
    if (count < kMaxRuns) runs[count++] = r;
  };
  Run current;
  bool open = false;
  for (int v = 0; v < height_; ++v) {
    const ColourClass c = image.at(u, v);
    if (open && c == current.c) {
      current.end = v;
      continue;
    }
    if (open) keep(current);
    open = is_pole_class(c);
    if (open) current = Run{c, v, v};
  }
  if (open) keep(current);

  const int n = static_cast<int>(top_to_bottom_.size());
  for (int i = 0; i + n <= count; ++i) {
    bool match = true;
    for (int j = 0; j < n && match; ++j) {
      const Run& r = runs[i + j];
      match = r.c == top_to_bottom_[static_cast<std::size_t>(j)] &&
              (j == 0 || r.start - runs[i + j - 1].end - 1 <= config_.max_gap_px);
    }
    if (match) return {runs[i].start, runs[i + n - 1].end};
  }
  return {};
}

PoleObservation PoleDetector::detect(const ClassImage& image) { return find(image, nullptr); }

PoleObservation PoleDetector::detect(const ClassImage& image, const YuyvView& frame) {
  if (frame.width() != width_ || frame.height() != height_) return {};
  return find(image, &frame);
}

double PoleDetector::luma_side(const std::uint8_t* row, int step, int lo, int hi) const {
  // The luma of pixel u is byte 2u of a YUYV row; d(j) the step from pixel j to j + 1.
  auto d = [row](int j) { return static_cast<int>(row[2 * (j + 1)]) - static_cast<int>(row[2 * j]); };
  lo = std::max({lo, step - config_.luma_search_px, 1});  // d(j - 1) and d(j + 1) exist
  hi = std::min({hi, step + config_.luma_search_px, width_ - 3});
  int best = -1, best_step = 0;
  for (int j = lo; j <= hi; ++j) {
    const int a = std::abs(d(j));
    // The nearest of equal steps to the class boundary.
    if (a > best_step || (a == best_step && best >= 0 && std::abs(j - step) < std::abs(best - step))) {
      best = j;
      best_step = a;
    }
  }
  if (best < 0 || best_step < config_.min_luma_step) return std::numeric_limits<double>::quiet_NaN();
  // The centroid of the step and its two neighbours: exact for an edge spread over up to
  // two pixels (a pixel that is part pole, part background), and the step's middle for a
  // hard one. A neighbour counts only as far as it goes the same way (inside the pole the
  // shading of its cylinder turns the other way when the background is brighter).
  const int sign = d(best) > 0 ? 1 : -1;
  const double a = std::max(0, sign * d(best - 1)), b = best_step, c = std::max(0, sign * d(best + 1));
  return best + 0.5 + (c - a) / (a + b + c);
}

PoleObservation PoleDetector::find(const ClassImage& image, const YuyvView* frame) {
  PoleObservation out;
  if (image.width() != width_ || image.height() != height_) return out;
  for (int u = 0; u < width_; ++u) columns_[static_cast<std::size_t>(u)] = scan_column(image, u);

  // The widest group of adjacent pole columns (one column's gap allowed, for noise).
  int best_u0 = -1, best_u1 = -2;
  for (int u = 0; u < width_;) {
    if (columns_[static_cast<std::size_t>(u)].top < 0) {
      ++u;
      continue;
    }
    int end = u;
    int w = u + 1;
    while (w < width_ && (columns_[static_cast<std::size_t>(w)].top >= 0 ||
                          (w + 1 < width_ && columns_[static_cast<std::size_t>(w + 1)].top >= 0))) {
      if (columns_[static_cast<std::size_t>(w)].top >= 0) end = w;
      ++w;
    }
    if (end - u > best_u1 - best_u0) {
      best_u0 = u;
      best_u1 = end;
    }
    u = w;
  }
  if (best_u1 - best_u0 + 1 < config_.min_columns) return out;

  int v0 = height_, v1 = -1;
  for (int u = best_u0; u <= best_u1; ++u) {
    const ColumnHit& h = columns_[static_cast<std::size_t>(u)];
    if (h.top < 0) continue;
    v0 = std::min(v0, h.top);
    v1 = std::max(v1, h.bottom);
  }
  out.found = true;
  out.box_v0 = v0;
  out.box_v1 = v1;

  // Per row, the pole's pixels: from a pole pixel among the group's columns, outward while
  // the pixels are pole colours (gaps up to max_gap_px bridged), so a slanted side is
  // followed past the columns that hold the whole stack.
  int box_u0 = width_, box_u1 = -1;
  const int middle = (best_u0 + best_u1) / 2;
  for (int v = v0; v <= v1; ++v) {
    const ColourClass* row = image.row(v);
    int seed = -1;
    for (int off = 0; off <= (best_u1 - best_u0) / 2 + 1 && seed < 0; ++off) {
      if (middle - off >= 0 && is_pole_class(row[middle - off])) seed = middle - off;
      else if (middle + off < width_ && is_pole_class(row[middle + off])) seed = middle + off;
    }
    int first = -1, last = -1;
    if (seed >= 0) {
      first = last = seed;
      for (int u = seed - 1, gap = 0; u >= 0 && gap <= config_.max_gap_px; --u) {
        if (is_pole_class(row[u])) {
          first = u;
          gap = 0;
        } else {
          ++gap;
        }
      }
      for (int u = seed + 1, gap = 0; u < width_ && gap <= config_.max_gap_px; ++u) {
        if (is_pole_class(row[u])) {
          last = u;
          gap = 0;
        } else {
          ++gap;
        }
      }
    }
    const auto i = static_cast<std::size_t>(v - v0);
    left_[i] = first < 0 ? std::numeric_limits<double>::quiet_NaN() : first - 0.5;
    right_[i] = first < 0 ? std::numeric_limits<double>::quiet_NaN() : last + 0.5;
    if (first < 0) continue;
    box_u0 = std::min(box_u0, first);
    box_u1 = std::max(box_u1, last);
    if (frame == nullptr) continue;
    // Each side's luma step near its class boundary, each looked for in its own half of
    // the row's pole so a narrow pole's other side is not taken.
    const std::uint8_t* luma = frame->row(v);
    const int half = (first + last) / 2;
    const double l = luma_side(luma, first - 1, 0, half - 1);
    const double r = luma_side(luma, last, half + 1, width_ - 1);
    if (std::isfinite(l)) {
      left_[i] = l;
      ++out.luma_sides;
    }
    if (std::isfinite(r)) {
      right_[i] = r;
      ++out.luma_sides;
    }
  }
  out.box_u0 = box_u0;
  out.box_u1 = box_u1;

  const bool horizontal = box_u0 >= config_.edge_margin_px && box_u1 <= width_ - 1 - config_.edge_margin_px;
  const bool vertical = v0 >= config_.vertical_margin_px && v1 <= height_ - 1 - config_.vertical_margin_px;
  if (!horizontal) return out;

  const int rows = v1 - v0 + 1;
  const int cap = static_cast<int>(config_.cap_fraction * rows);
  double la = 0, lb = 0, ra = 0, rb = 0;
  if (!fit_line(left_, cap, rows - 1 - cap, v0, la, lb) || !fit_line(right_, cap, rows - 1 - cap, v0, ra, rb))
    return out;
  const double top = v0 - 0.5, bottom = v1 + 0.5;
  std::array<FeaturePoint, 4> corners{FeaturePoint{la + lb * top, top}, FeaturePoint{ra + rb * top, top},
                                      FeaturePoint{la + lb * bottom, bottom}, FeaturePoint{ra + rb * bottom, bottom}};
  out.f_h_measured = true;
  out.f_h = ((corners[1].x - corners[0].x) + (corners[3].x - corners[2].x)) / 2.0;
  if (!vertical) return out;  // cut by the frame's top or bottom: those are not the pole's corners
  out.complete = true;
  out.f_v_measured = true;
  out.corners = corners;
  for (const auto& p : corners) {
    out.centre.x += p.x / 4.0;
    out.centre.y += p.y / 4.0;
  }
  out.f_v = ((corners[2].y - corners[0].y) + (corners[3].y - corners[1].y)) / 2.0;
  return out;
}

}  // namespace touchline::vision
