#include "touchline/vision/qr_corner_refinement.hpp"

#include <algorithm>
#include <cmath>

namespace touchline::vision {

namespace {

struct Vec {
  double x = 0.0, y = 0.0;
};
Vec operator+(Vec a, Vec b) { return {a.x + b.x, a.y + b.y}; }
Vec operator-(Vec a, Vec b) { return {a.x - b.x, a.y - b.y}; }
Vec operator*(double k, Vec a) { return {k * a.x, k * a.y}; }
double dot(Vec a, Vec b) { return a.x * b.x + a.y * b.y; }
double norm(Vec a) { return std::sqrt(dot(a, a)); }

// Bilinear luma at (x, y); nullopt outside the image.
std::optional<double> luma_at(const LumaImage& im, Vec p) {
  if (!(p.x >= 0.0) || !(p.y >= 0.0) || !(p.x <= im.width - 1.0) || !(p.y <= im.height - 1.0)) return std::nullopt;
  const int x0 = std::min(static_cast<int>(p.x), im.width - 2), y0 = std::min(static_cast<int>(p.y), im.height - 2);
  const double fx = p.x - x0, fy = p.y - y0;
  const auto at = [&](int x, int y) {
    return static_cast<double>(im.data[static_cast<std::size_t>(y) * im.row_stride + static_cast<std::size_t>(x) * im.pixel_stride]);
  };
  return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) + fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
}

// A line through `point` along the unit vector `dir`.
struct Line {
  Vec point, dir;
};

std::optional<Vec> intersect(const Line& a, const Line& b) {
  const double den = a.dir.x * b.dir.y - a.dir.y * b.dir.x;
  if (std::abs(den) < 1e-9) return std::nullopt;
  const Vec d = b.point - a.point;
  const double t = (d.x * b.dir.y - d.y * b.dir.x) / den;
  return a.point + t * a.dir;
}

// Smaller modules leave too little of the dark ring and the white zone for the two levels
// (measured on jittered frames: with 2.2 px modules, corners off by up to 3.8 px, 0.5 px
// on average; with 3 px and more, 0.41 px at worst).
constexpr double kMinModulePx = 2.5;
constexpr int kMaxPoints = 400;  // half a module apart along a side of a version-40 code's 177

// Accumulates one side's crossings and fits its line.
struct SideFit {
  std::array<Vec, kMaxPoints> points{};
  int count = 0;
  void add(Vec p) {
    if (count < kMaxPoints) points[count++] = p;
  }
  std::optional<Line> line() const {
    if (count < 6) return std::nullopt;
    Vec c;
    for (int i = 0; i < count; ++i) c = c + (1.0 / count) * points[i];
    double sxx = 0, sxy = 0, syy = 0;
    for (int i = 0; i < count; ++i) {
      const Vec d = points[i] - c;
      sxx += d.x * d.x;
      sxy += d.x * d.y;
      syy += d.y * d.y;
    }
    // The principal direction of the scatter.
    const double angle = 0.5 * std::atan2(2.0 * sxy, sxx - syy);
    return Line{c, {std::cos(angle), std::sin(angle)}};
  }
};

// Where the luma crosses from the dark ring (inside) to the white quiet zone (outside) on
// the line through `at` along the outward unit normal `out`, within `reach` either side;
// `module` the module's size in pixels. nullopt when there is no such step there.
std::optional<Vec> crossing(const LumaImage& im, Vec at, Vec out, double reach, double module, double gate) {
  constexpr double kStep = 0.1;
  constexpr int kMaxSamples = 256;
  std::array<double, kMaxSamples> profile{};
  const int half = std::min(static_cast<int>(reach / kStep), kMaxSamples / 2 - 1);
  const int n = 2 * half + 1;
  double lo = 1e9, hi = -1e9;
  for (int i = 0; i < n; ++i) {
    const auto v = luma_at(im, at + ((i - half) * kStep) * out);
    if (!v) return std::nullopt;
    profile[i] = *v;
    lo = std::min(lo, *v);
    hi = std::max(hi, *v);
  }
  if (hi - lo < 30.0) return std::nullopt;
  // The upward crossing of the middle level nearest the expected side.
  const double mid = 0.5 * (lo + hi);
  int best = -1;
  for (int i = 0; i + 1 < n; ++i) {
    if (profile[i] < mid && profile[i + 1] >= mid && (best < 0 || std::abs(i - half) < std::abs(best - half))) best = i;
  }
  if (best < 0 || std::abs(best - half) * kStep > gate) return std::nullopt;
  // Dark for most of a module inside, white for a module outside (the quiet zone).
  const auto mean = [&](double from, double to) -> std::optional<double> {
    double sum = 0.0;
    int count = 0;
    for (double t = from; t <= to; t += kStep) {
      const auto v = luma_at(im, at + ((best - half) * kStep + t) * out);
      if (!v) return std::nullopt;
      sum += *v;
      ++count;
    }
    return count > 0 ? std::optional<double>(sum / count) : std::nullopt;
  };
  const auto dark = mean(-0.8 * module, -0.3 * module);
  const auto white = mean(0.3 * module, 1.2 * module);
  if (!dark || !white || *white - *dark < 30.0) return std::nullopt;
  // The crossing of the halfway level between the two, interpolated between samples.
  const double level = 0.5 * (*dark + *white);
  const int from = std::max(0, best - static_cast<int>(0.5 * module / kStep));
  const int to = std::min(n - 1, best + static_cast<int>(0.5 * module / kStep));
  for (int i = from; i < to; ++i) {
    if (profile[i] < level && profile[i + 1] >= level) {
      const double f = (level - profile[i]) / (profile[i + 1] - profile[i]);
      return at + ((i + f - half) * kStep) * out;
    }
  }
  return std::nullopt;
}

// The first dark run from `from` along the unit vector `along`, `depth` in from the side
// (`inward`): within the first row of modules, a finder's outer ring, 7 modules (the
// separator after it is light). nullopt without one.
std::optional<double> finder_run(const LumaImage& im, Vec from, Vec along, Vec inward, double length, double depth) {
  const Vec start = from + depth * inward;
  double lo = 1e9, hi = -1e9;
  for (double t = 0.0; t <= length; t += 0.5) {
    if (const auto v = luma_at(im, start + t * along)) {
      lo = std::min(lo, *v);
      hi = std::max(hi, *v);
    }
  }
  if (hi - lo < 30.0) return std::nullopt;
  const double mid = 0.5 * (lo + hi);
  double run_start = -1.0;
  for (double t = -2.0; t <= length; t += 0.25) {
    const auto v = luma_at(im, start + t * along);
    if (!v) continue;
    if (*v < mid && run_start < 0.0) run_start = t;
    if (*v >= mid && run_start >= 0.0) return t - run_start;
  }
  return std::nullopt;
}

// A module's size in pixels: the top-left finder's ring along the top and down the left
// side, 7 modules each.
std::optional<double> module_size(const LumaImage& im, const std::array<Vec, 4>& c) {
  const Vec top = c[1] - c[0], left = c[3] - c[0];
  const double top_length = norm(top), left_length = norm(left);
  if (!(top_length > 20.0) || !(left_length > 20.0)) return std::nullopt;
  const Vec along = (1.0 / top_length) * top, down = (1.0 / left_length) * left;
  // At a sixth, a third and half of the smallest module in (a version-1 code's, 21
  // across): the decoder's corners may be a pixel or two off, and a scan along the very
  // edge breaks off early. The longest run is the ring's: no run in the first row is longer.
  const auto longest = [&](Vec along_side, Vec inward, double side) -> std::optional<double> {
    std::optional<double> best;
    for (const double k : {1.0 / 6.0, 1.0 / 3.0, 0.5}) {
      const auto run = finder_run(im, c[0], along_side, inward, side, std::max(side / 21.0 * k, 0.5));
      if (run && (!best || *run > *best)) best = run;
    }
    return best;
  };
  const auto a = longest(along, down, top_length);
  const auto b = longest(down, along, left_length);
  if (!a || !b) return std::nullopt;
  const double module = (*a + *b) / 14.0;
  // A version-1 code has 21 modules across, a version-40 code 177.
  if (!(top_length / module > 19.0) || !(top_length / module < 180.0)) return std::nullopt;
  if (module < kMinModulePx) return std::nullopt;
  return module;
}

}  // namespace

std::optional<std::array<hal::Pixel, 4>> refine_qr_corners(const LumaImage& im, const std::array<hal::Pixel, 4>& in,
                                                            double max_shift_px) {
  if (im.data == nullptr || im.width < 2 || im.height < 2) return std::nullopt;
  std::array<Vec, 4> c{};
  for (std::size_t i = 0; i < 4; ++i) c[i] = {in[i][0], in[i][1]};
  const auto module_px = module_size(im, c);
  if (!module_px) return std::nullopt;
  for (int pass = 0; pass < 3; ++pass) {
    const Vec centre = 0.25 * (c[0] + c[1] + c[2] + c[3]);
    // Each side from corner `a` to corner `b`, with the stretches near a (and near b) that
    // a finder's ring darkens.
    struct Side {
      int a, b;
      bool near_a, near_b;
    };
    constexpr std::array<Side, 4> sides = {{{0, 1, true, true},    // top: the top-left and top-right finders
                                            {1, 2, true, false},   // right: the top-right finder
                                            {3, 2, true, false},   // bottom: the bottom-left finder
                                            {0, 3, true, true}}};  // left: the top-left and bottom-left finders
    std::array<Line, 4> lines{};
    for (std::size_t s = 0; s < 4; ++s) {
      const Vec a = c[sides[s].a], b = c[sides[s].b];
      const Vec ab = b - a;
      const double length = norm(ab);
      const Vec unit = (1.0 / length) * ab;
      const double module = *module_px;
      Vec out{unit.y, -unit.x};
      if (dot(out, a - centre) < 0.0) out = -1.0 * out;
      SideFit fit;
      const double reach = std::max(1.5 * module, 2.5);
      if (pass == 0) {
        for (double m = 0.5; m <= 6.5; m += 0.5) {
          if (sides[s].near_a) {
            if (const auto p = crossing(im, a + (m * module) * unit, out, reach, module, reach)) fit.add(*p);
          }
          if (sides[s].near_b) {
            if (const auto p = crossing(im, b - (m * module) * unit, out, reach, module, reach)) fit.add(*p);
          }
        }
      } else {
        // Along the whole side, within half a module of the last pass's line: a dark
        // module on the edge gives the edge; a light one gives no step there (the step a
        // module further in is outside the gate).
        for (double t = 0.5 * module; t <= length - 0.5 * module; t += 0.5 * module) {
          if (const auto p = crossing(im, a + t * unit, out, reach, module, 0.5 * module)) fit.add(*p);
        }
      }
      const auto line = fit.line();
      if (!line) return std::nullopt;
      lines[s] = *line;
    }
    const auto tl = intersect(lines[0], lines[3]), tr = intersect(lines[0], lines[1]);
    const auto br = intersect(lines[1], lines[2]), bl = intersect(lines[2], lines[3]);
    if (!tl || !tr || !br || !bl) return std::nullopt;
    c = {*tl, *tr, *br, *bl};
  }
  std::array<hal::Pixel, 4> result{};
  for (std::size_t i = 0; i < 4; ++i) {
    // The decoder's bottom-right corner is its own estimate (no finder there): it may be
    // further off.
    const double allowed = i == 2 ? std::max(max_shift_px, 2.0 * *module_px) : max_shift_px;
    if (!(norm(c[i] - Vec{in[i][0], in[i][1]}) <= allowed)) return std::nullopt;
    result[i] = {c[i].x, c[i].y};
  }
  return result;
}

}  // namespace touchline::vision
