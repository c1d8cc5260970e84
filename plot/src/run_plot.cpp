#include "touchline/plot/run_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <opencv2/imgproc.hpp>

#include "touchline/image/png.hpp"
#include "touchline/localization/geometry.hpp"

namespace touchline::plot {

namespace {

// OpenCV draws with 4 fractional bits: positions are kept to 1/16 pixel, so that a path
// sampled every few centimetres does not wobble on the pixel grid.
constexpr int kShift = 4;
constexpr double kSub = 16.0;

constexpr int kTitleBand = 64;     // the title's two lines
constexpr int kLegendWidth = 310;  // the legend's column, right of the field
constexpr int kAxisLeft = 56;      // room for the y axis's labels
constexpr int kAxisBottom = 44;    // room for the x axis's labels

const cv::Scalar kBackground(252, 252, 250);
const cv::Scalar kInk(40, 40, 40);        // text, outlines
const cv::Scalar kMutedInk(110, 110, 110);
const cv::Scalar kLine(255, 255, 255);    // painted lines, whiter than the model's white to stand out
const cv::Scalar kWall(95, 95, 100);
const cv::Scalar kRay(60, 60, 120);
const cv::Scalar kCorner(200, 0, 140);

cv::Scalar scalar(const field::Rgb& c) { return {double(c.r), double(c.g), double(c.b)}; }
cv::Scalar lighten(const field::Rgb& c, double toward_white) {
  const auto mix = [&](std::uint8_t v) { return v + (255.0 - v) * toward_white; };
  return {mix(c.r), mix(c.g), mix(c.b)};
}
cv::Scalar darken(const field::Rgb& c, double factor) { return {c.r * factor, c.g * factor, c.b * factor}; }

std::string format(const char* fmt, auto... args) {
  char b[256];
  std::snprintf(b, sizeof b, fmt, args...);
  return b;
}

// The picture's field rectangle and its mapping, in whole pixels and 1/16ths.
struct View {
  PlotFrame frame;
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;  // metres shown
  cv::Point px(double x, double y) const {
    const auto p = frame.to_px(x, y);
    return {static_cast<int>(std::lround(p[0] * kSub)), static_cast<int>(std::lround(p[1] * kSub))};
  }
  cv::Point whole(double x, double y) const {
    const auto p = frame.to_px(x, y);
    return {static_cast<int>(std::lround(p[0])), static_cast<int>(std::lround(p[1]))};
  }
  int length(double m) const { return std::max(1, static_cast<int>(std::lround(m * frame.scale_px_per_m * kSub))); }
};

struct Bounds {
  double x_min = 1e300, x_max = -1e300, y_min = 1e300, y_max = -1e300;
  void add(double x, double y) {
    x_min = std::min(x_min, x);
    x_max = std::max(x_max, x);
    y_min = std::min(y_min, y);
    y_max = std::max(y_max, y);
  }
};

// What a goal covers on the floor: its mouth on the goal line and its back, `depth` behind.
std::array<field::Point2, 4> goal_outline(const field::Goal& g) {
  const auto mouth = field::goal_mouth(g);
  const double bx = -std::cos(g.facing_rad) * g.depth_m, by = -std::sin(g.facing_rad) * g.depth_m;
  return {mouth.left, mouth.right, field::Point2{mouth.right[0] + bx, mouth.right[1] + by},
          field::Point2{mouth.left[0] + bx, mouth.left[1] + by}};
}

// Everything the field holds and the paths, inside the area grown by a quarter each way
// (an estimate that drifted far off should not shrink the field to a stamp).
View fit_view(const boards::RunTrack& track, const field::Field& f, const cv::Rect& panel) {
  const double hl = f.area_length_m() / 2.0, hw = f.area_width_m() / 2.0;
  Bounds b;
  b.add(-hl, -hw);
  b.add(hl, hw);
  for (const auto& g : f.goals)
    for (const auto& p : goal_outline(g)) b.add(p[0], p[1]);
  for (const auto& p : f.poles) b.add(p.position[0], p.position[1]);
  for (const auto& p : f.beacons) b.add(p.position[0], p.position[1]);
  for (const auto& p : f.coded_landmarks) b.add(p.center[0], p.center[1]);
  for (const auto& w : f.walls) {
    b.add(w.from[0], w.from[1]);
    b.add(w.to[0], w.to[1]);
  }
  const double lim_x = 1.25 * std::max(hl, 0.5), lim_y = 1.25 * std::max(hw, 0.5);
  const auto add_clamped = [&](double x, double y) {
    b.add(std::clamp(x, -lim_x, lim_x), std::clamp(y, -lim_y, lim_y));
  };
  for (const auto& p : track.truth) add_clamped(p.x_m, p.y_m);
  for (const auto& m : track.methods)
    for (const auto& e : m.poses) add_clamped(e.pose.x_m, e.pose.y_m);
  const double margin = 0.04 * std::max(b.x_max - b.x_min, b.y_max - b.y_min);
  View v;
  v.x_min = b.x_min - margin;
  v.x_max = b.x_max + margin;
  v.y_min = b.y_min - margin;
  v.y_max = b.y_max + margin;
  const double scale = std::min(panel.width / (v.x_max - v.x_min), panel.height / (v.y_max - v.y_min));
  v.frame.scale_px_per_m = scale;
  // Centred in the panel.
  v.frame.origin_x_px = panel.x + panel.width / 2.0 - scale * (v.x_min + v.x_max) / 2.0;
  v.frame.origin_y_px = panel.y + panel.height / 2.0 + scale * (v.y_min + v.y_max) / 2.0;
  return v;
}

// Drawn on a copy, then blended in at `alpha`: what is not drawn on stays as it was.
class Translucent {
 public:
  Translucent(cv::Mat& image, double alpha) : image_(image), layer_(image.clone()), alpha_(alpha) {}
  ~Translucent() { cv::addWeighted(layer_, alpha_, image_, 1.0 - alpha_, 0.0, image_); }
  Translucent(const Translucent&) = delete;
  Translucent& operator=(const Translucent&) = delete;
  cv::Mat& layer() { return layer_; }

 private:
  cv::Mat& image_;
  cv::Mat layer_;
  double alpha_;
};

void text(cv::Mat& img, const std::string& s, cv::Point at, double size, const cv::Scalar& colour, int weight = 1) {
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, size, colour, weight, cv::LINE_AA);
}
int text_width(const std::string& s, double size, int weight = 1) {
  int baseline = 0;
  return cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, size, weight, &baseline).width;
}
// Cut to fit `width` pixels, with "..." when cut.
std::string fit(std::string s, double size, int width, int weight = 1) {
  if (text_width(s, size, weight) <= width) return s;
  while (!s.empty() && text_width(s + "...", size, weight) > width) s.pop_back();
  return s + "...";
}

void draw_field(cv::Mat& img, const View& v, const field::Field& f) {
  const double hl = f.area_length_m() / 2.0, hw = f.area_width_m() / 2.0;
  // The carpet lightened, so that the paths in strong colours read well on it.
  cv::rectangle(img, v.px(-hl, hw), v.px(hl, -hw), lighten(f.carpet, 0.55), cv::FILLED, cv::LINE_AA, kShift);
  if (f.grid) {
    // The AVBSLS paper's blocks, faint: the measure its correct-block rate counts in.
    Translucent faint(img, 0.16);
    const auto& g = *f.grid;
    const double gw = g.block_m * g.columns / 2.0, gh = g.block_m * g.rows / 2.0;
    for (int c = 0; c <= g.columns; ++c) {
      const double x = -gw + c * g.block_m;
      cv::line(faint.layer(), v.px(x, -gh), v.px(x, gh), kInk, 1, cv::LINE_AA, kShift);
    }
    for (int r = 0; r <= g.rows; ++r) {
      const double y = -gh + r * g.block_m;
      cv::line(faint.layer(), v.px(-gw, y), v.px(gw, y), kInk, 1, cv::LINE_AA, kShift);
    }
  }
  const auto width_px = [&](double m) { return std::max(1, static_cast<int>(std::lround(m * v.frame.scale_px_per_m))); };
  for (const auto& l : f.lines) {
    cv::line(img, v.px(l.from[0], l.from[1]), v.px(l.to[0], l.to[1]), kLine, width_px(l.width_m), cv::LINE_AA, kShift);
  }
  for (const auto& c : f.circles) {
    cv::circle(img, v.px(c.center[0], c.center[1]), v.length(c.radius_m), kLine, width_px(c.width_m), cv::LINE_AA,
               kShift);
  }
  const int wall_px = std::max(3, width_px(0.02));
  if (f.walled) cv::rectangle(img, v.px(-hl, hw), v.px(hl, -hw), kWall, wall_px, cv::LINE_AA, kShift);
  for (const auto& w : f.walls) {
    cv::line(img, v.px(w.from[0], w.from[1]), v.px(w.to[0], w.to[1]), kWall, wall_px, cv::LINE_AA, kShift);
  }
  for (const auto& g : f.goals) {
    std::vector<cv::Point> outline;
    for (const auto& p : goal_outline(g)) outline.push_back(v.px(p[0], p[1]));
    cv::fillConvexPoly(img, outline, scalar(g.color), cv::LINE_AA, kShift);
    cv::polylines(img, outline, true, kInk, 1, cv::LINE_AA, kShift);
  }
  for (const auto& c : f.corners) {
    // ERSOW's L corners: their arms, a little way along the lines, and the junction.
    const double arm = std::max(0.3, 14.0 / v.frame.scale_px_per_m);
    for (const double a : c.arms_rad) {
      cv::line(img, v.px(c.position[0], c.position[1]),
               v.px(c.position[0] + arm * std::cos(a), c.position[1] + arm * std::sin(a)), kCorner, 3, cv::LINE_AA,
               kShift);
    }
    cv::circle(img, v.px(c.position[0], c.position[1]), 4 * static_cast<int>(kSub), kCorner, cv::FILLED, cv::LINE_AA,
               kShift);
  }
  for (const auto& c : f.coded_landmarks) {
    // A QR plate seen from above: a bar across its facing, and a tick out of its face.
    const double half = std::max(c.size_m, 10.0 / v.frame.scale_px_per_m) / 2.0;
    const double fx = std::cos(c.facing_rad), fy = std::sin(c.facing_rad);
    const auto a = v.px(c.center[0] - fy * half, c.center[1] + fx * half);
    const auto b = v.px(c.center[0] + fy * half, c.center[1] - fx * half);
    cv::line(img, a, b, kInk, 5, cv::LINE_AA, kShift);
    cv::line(img, a, b, kLine, 1, cv::LINE_AA, kShift);
    cv::line(img, v.px(c.center[0], c.center[1]), v.px(c.center[0] + fx * half, c.center[1] + fy * half), kInk, 2,
             cv::LINE_AA, kShift);
    text(img, c.id, v.whole(c.center[0], c.center[1]) + cv::Point(6, -6), 0.38, kInk);
  }
  for (const auto& p : f.poles) {
    // Its segments as rings, the bottom one outside.
    const int r = std::max(7 * static_cast<int>(kSub), v.length(p.radius_m));
    const auto at = v.px(p.position[0], p.position[1]);
    const auto n = p.segments.size();
    for (std::size_t i = 0; i < n; ++i) {
      const int ri = static_cast<int>(std::lround(r * static_cast<double>(n - i) / static_cast<double>(n)));
      cv::circle(img, at, ri, scalar(p.segments[i]), cv::FILLED, cv::LINE_AA, kShift);
    }
    cv::circle(img, at, r, kInk, 1, cv::LINE_AA, kShift);
    text(img, p.id, v.whole(p.position[0], p.position[1]) + cv::Point(r / static_cast<int>(kSub) + 4, 4), 0.4, kInk);
  }
  for (const auto& b : f.beacons) {
    const auto c = v.whole(b.position[0], b.position[1]);
    const std::vector<cv::Point> diamond = {c + cv::Point(0, -7), c + cv::Point(7, 0), c + cv::Point(0, 7),
                                            c + cv::Point(-7, 0)};
    cv::fillConvexPoly(img, diamond, scalar(b.color), cv::LINE_AA);
    cv::polylines(img, diamond, true, kInk, 1, cv::LINE_AA);
    text(img, b.id, c + cv::Point(10, 4), 0.4, kInk);
  }
}

// Ticks in metres along the bottom and left of the shown area, and a 1-2-5 scale bar.
// The robots standing on the field ([world] other_robots): dark discs, their true size.
void draw_other_robots(cv::Mat& img, const View& v, const boards::Board& board) {
  const auto& w = board.world;
  if (!w.has("other_robots")) return;
  const double radius = w.number("other_robot_radius_m");
  std::size_t n = 0;
  for (const auto& o : w.points("other_robots")) {
    const auto at = v.px(o[0], o[1]);
    const int r = std::max(4 * static_cast<int>(kSub), v.length(radius));
    cv::circle(img, at, r, cv::Scalar(40, 40, 44), cv::FILLED, cv::LINE_AA, kShift);
    cv::circle(img, at, r, kInk, 1, cv::LINE_AA, kShift);
    text(img, format("robot %zu", ++n), v.whole(o[0], o[1]) + cv::Point(r / static_cast<int>(kSub) + 4, 4), 0.4, kInk);
  }
}

void draw_axes(cv::Mat& img, const View& v) {
  const auto corner_bl = v.whole(v.x_min, v.y_min), corner_tr = v.whole(v.x_max, v.y_max);
  cv::rectangle(img, corner_bl, corner_tr, kMutedInk, 1, cv::LINE_AA);
  const double step = tick_step(std::max(v.x_max - v.x_min, v.y_max - v.y_min), 8);
  for (double x = std::ceil(v.x_min / step) * step; x <= v.x_max; x += step) {
    const auto p = v.whole(x, v.y_min);
    cv::line(img, p, p + cv::Point(0, 5), kMutedInk, 1, cv::LINE_AA);
    const auto s = format("%g", std::abs(x) < 1e-9 ? 0.0 : x);
    text(img, s, p + cv::Point(-text_width(s, 0.4) / 2, 19), 0.4, kMutedInk);
  }
  for (double y = std::ceil(v.y_min / step) * step; y <= v.y_max; y += step) {
    const auto p = v.whole(v.x_min, y);
    cv::line(img, p, p - cv::Point(5, 0), kMutedInk, 1, cv::LINE_AA);
    const auto s = format("%g", std::abs(y) < 1e-9 ? 0.0 : y);
    text(img, s, p + cv::Point(-9 - text_width(s, 0.4), 5), 0.4, kMutedInk);
  }
  text(img, "x, m", cv::Point(corner_tr.x - text_width("x, m", 0.42), corner_bl.y + 36), 0.42, kMutedInk);
  text(img, "y, m", cv::Point(corner_bl.x - 48, corner_tr.y - 8), 0.42, kMutedInk);
}

// A polyline, solid or dashed (dash and gap in pixels, along its length).
void path(cv::Mat& img, const std::vector<cv::Point>& pts, const cv::Scalar& colour, int thickness, int dash_px,
          int gap_px) {
  if (pts.size() < 2) return;
  if (dash_px <= 0) {
    cv::polylines(img, pts, false, colour, thickness, cv::LINE_AA, kShift);
    return;
  }
  const double dash = dash_px * kSub, period = (dash_px + gap_px) * kSub;
  double along = 0.0;  // where the current segment starts, in the pattern
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const cv::Point2d a(pts[i - 1]), b(pts[i]);
    const double len = cv::norm(b - a);
    for (double s = 0.0; s < len;) {
      const double phase = std::fmod(along + s, period);
      const double run = phase < dash ? dash - phase : period - phase;
      const double e = std::min(len, s + run);
      if (phase < dash) {
        const cv::Point2d p = a + (b - a) * (s / len), q = a + (b - a) * (e / len);
        cv::line(img, cv::Point(p), cv::Point(q), colour, thickness, cv::LINE_AA, kShift);
      }
      s = e;
    }
    along += len;
  }
}

// Method n's line style: the acted-on estimate solid, the others dashed, each its own way.
std::array<int, 2> dash_of(std::size_t n) {
  static constexpr std::array<std::array<int, 2>, 4> styles = {{{0, 0}, {9, 6}, {3, 4}, {14, 4}}};
  return styles[std::min(n, styles.size() - 1)];
}

const boards::MethodScore* score_of(const boards::RunSummary& s, const std::string& name) {
  for (const auto& m : s.localization.methods)
    if (m.name == name) return &m;
  return nullptr;
}

std::optional<localization::Ellipse2> ellipse_of(const localization::PoseEstimate& e, double confidence) {
  localization::Gaussian2 g;
  g.mean = {e.pose.x_m, e.pose.y_m};
  g.cov << e.cov(0, 0), e.cov(0, 1), e.cov(1, 0), e.cov(1, 1);
  return localization::ellipse(g, confidence);
}

void draw_ellipse(cv::Mat& img, const View& v, const localization::Ellipse2& el, const cv::Scalar& colour,
                  int thickness) {
  // The picture's y runs down: angles turn the other way.
  const cv::Size axes(std::max(1, v.length(el.semi_major)), std::max(1, v.length(el.semi_minor)));
  cv::ellipse(img, v.px(el.center.x(), el.center.y()), axes, -hal::rad_to_deg(el.angle_rad), 0, 360, colour, thickness,
              cv::LINE_AA, kShift);
}

// Where a sighting's landmark stands.
std::optional<field::Point2> landmark_at(const boards::LandmarkSighting& s, const field::Field& f) {
  switch (s.kind) {
    case field::LandmarkKind::goal: {
      if (s.index >= f.goals.size()) return std::nullopt;
      const auto mouth = field::goal_mouth(f.goals[s.index]);
      return s.post == 0 ? mouth.left : mouth.right;
    }
    case field::LandmarkKind::pole:
      if (s.index >= f.poles.size()) return std::nullopt;
      return f.poles[s.index].position;
    case field::LandmarkKind::beacon:
      if (s.index >= f.beacons.size()) return std::nullopt;
      return field::Point2{f.beacons[s.index].position[0], f.beacons[s.index].position[1]};
    default:
      return std::nullopt;
  }
}

void draw_sightings(cv::Mat& img, const View& v, const boards::RunTrack& track, const field::Field& f) {
  {
    // Faint and many: drawn without anti-aliasing, which at this alpha looks the same and
    // leaves a fifth less for the PNG to store.
    Translucent faint(img, 0.08);
    for (const auto& s : track.sightings) {
      const auto at = landmark_at(s, f);
      if (!at) continue;
      cv::line(faint.layer(), v.px(s.from.x_m, s.from.y_m), v.px((*at)[0], (*at)[1]), kRay, 1, cv::LINE_8, kShift);
    }
  }
  // Where each frame put a goal's corner: the scatter of the measurement around it.
  for (const auto& s : track.sightings) {
    if (!s.located || s.kind != field::LandmarkKind::goal || s.index >= f.goals.size()) continue;
    cv::circle(img, v.px(s.at[0], s.at[1]), 2 * static_cast<int>(kSub), darken(f.goals[s.index].color, 0.55),
               cv::FILLED, cv::LINE_AA, kShift);
  }
}

// A robot at `pose`: a triangle pointing along its heading.
void robot_marker(cv::Mat& img, const View& v, const hal::Pose2& pose, const cv::Scalar& colour) {
  const double size = 11.0 / v.frame.scale_px_per_m;
  const double c = std::cos(pose.theta_rad), s = std::sin(pose.theta_rad);
  const auto at = [&](double fwd, double left) {
    return v.px(pose.x_m + c * fwd - s * left, pose.y_m + s * fwd + c * left);
  };
  const std::vector<cv::Point> tri = {at(size, 0.0), at(-0.6 * size, 0.55 * size), at(-0.6 * size, -0.55 * size)};
  cv::fillConvexPoly(img, tri, colour, cv::LINE_AA, kShift);
}

class Legend {
 public:
  Legend(cv::Mat& img, int x, int y, int width) : img_(img), x_(x), y_(y), width_(width) {}
  // A sample of the symbol in the first 40 pixels, the text after it.
  template <class Symbol>
  void entry(const std::string& label, const std::vector<std::string>& details, Symbol&& symbol) {
    symbol(img_, cv::Point(x_, y_ - 4), cv::Point(x_ + 34, y_ - 4));
    text(img_, fit(label, 0.48, width_ - 44), cv::Point(x_ + 44, y_), 0.48, kInk);
    y_ += 18;
    for (const auto& d : details) {
      text(img_, fit(d, 0.4, width_ - 44), cv::Point(x_ + 44, y_), 0.4, kMutedInk);
      y_ += 16;
    }
    y_ += 6;
  }
  void heading(const std::string& s) {
    y_ += 6;
    text(img_, s, cv::Point(x_, y_), 0.5, kInk, 1);
    y_ += 22;
  }
  void note(const std::string& s) {
    text(img_, fit(s, 0.4, width_), cv::Point(x_, y_), 0.4, kMutedInk);
    y_ += 17;
  }

 private:
  cv::Mat& img_;
  int x_, y_, width_;
};

std::vector<std::string> method_detail(const boards::MethodScore* m) {
  if (m == nullptr) return {"not scored: no simulated world"};
  return {format("RMSE %.1f cm, max %.1f cm", 100.0 * m->position_rmse_m, 100.0 * m->position_error_max_m),
          format("heading RMSE %.1f deg", m->heading_rmse_deg)};
}

// An ellipse whose half-length passes this would cover most of the field: a quarter of the
// area's shorter side.
double ellipse_limit_m(const field::Field& f) { return 0.25 * std::min(f.area_length_m(), f.area_width_m()); }

// A round length about a third of the legend's width, at the field's scale.
void draw_scale_bar(cv::Mat& img, const View& v, cv::Point left, int width) {
  const double bar = tick_step(width / v.frame.scale_px_per_m, 3);
  const int bar_px = static_cast<int>(std::lround(bar * v.frame.scale_px_per_m));
  const cv::Point right = left + cv::Point(bar_px, 0);
  cv::line(img, left, right, kInk, 2);
  cv::line(img, left + cv::Point(0, -5), left + cv::Point(0, 4), kInk, 2);
  cv::line(img, right + cv::Point(0, -5), right + cv::Point(0, 4), kInk, 2);
  const auto label = bar >= 1.0 ? format("%g m", bar) : format("%g cm", bar * 100.0);
  text(img, label, right + cv::Point(10, 5), 0.45, kInk);
}

void draw_legend(cv::Mat& img, int x, int width, const boards::RunSummary& s, const boards::Board& board,
                 const RunPlotOptions& o, int ellipses_drawn, int ellipses_too_wide) {
  const auto& track = s.track;
  const auto& f = board.field.model;
  Legend legend(img, x, kTitleBand + 30, width);
  legend.heading("Paths");
  if (!track.truth.empty()) {
    legend.entry("ground truth", {format("driven %.1f m", s.distance_driven_m)}, [](cv::Mat& m, cv::Point a, cv::Point b) {
      cv::line(m, a, b, scalar(truth_colour()), 2, cv::LINE_AA);
    });
  }
  for (std::size_t i = 0; i < track.methods.size(); ++i) {
    const auto& name = track.methods[i].name;
    const auto colour = scalar(method_colour(i));
    const auto dash = dash_of(i);
    legend.entry(i == 0 ? name + " (acted on)" : name, method_detail(score_of(s, name)),
                 [&](cv::Mat& m, cv::Point a, cv::Point b) {
                   path(m, {a * static_cast<int>(kSub), b * static_cast<int>(kSub)}, colour, 2, dash[0], dash[1]);
                 });
  }
  // A method the summary scores but the track does not hold (none yet): listed, unplotted.
  for (const auto& m : s.localization.methods) {
    const bool tracked = std::any_of(track.methods.begin(), track.methods.end(),
                                     [&](const boards::MethodTrack& t) { return t.name == m.name; });
    if (!tracked) legend.entry(m.name + " (no path kept)", method_detail(&m), [](cv::Mat&, cv::Point, cv::Point) {});
  }
  if (!track.methods.empty()) {
    legend.entry(format("%.0f%% ellipse of %s", 100.0 * o.ellipse_confidence, track.methods[0].name.c_str()),
                 ellipses_too_wide == 0
                     ? std::vector<std::string>{format("every %g s", o.ellipse_interval_s)}
                     : std::vector<std::string>{format("every %g s: %d drawn, %d wider", o.ellipse_interval_s,
                                                       ellipses_drawn, ellipses_too_wide),
                                                format("than %.2g m across left out", 2.0 * ellipse_limit_m(f))},
                 [](cv::Mat& m, cv::Point a, cv::Point b) {
                   cv::ellipse(m, (a + b) / 2, cv::Size(15, 7), -20, 0, 360, scalar(method_colour(0)), 1, cv::LINE_AA);
                 });
  }
  if (!track.sightings.empty()) {
    legend.heading("Landmarks seen");
    legend.entry(format("%zu sightings", track.sightings.size()),
                 {"rays from the robot's true pose", format("(a frame every %g s at most)", track.interval_s)},
                 [](cv::Mat& m, cv::Point a, cv::Point b) { cv::line(m, a, b, kRay, 1, cv::LINE_AA); });
    const bool located = std::any_of(track.sightings.begin(), track.sightings.end(),
                                     [](const boards::LandmarkSighting& l) { return l.located; });
    if (located) {
      legend.entry("goal corners as measured", {"measured, laid off the true pose"},
                   [&](cv::Mat& m, cv::Point a, cv::Point b) {
                     const auto c = darken(f.goals.empty() ? field::Rgb{} : f.goals[0].color, 0.55);
                     for (int k = 0; k < 4; ++k) cv::circle(m, a + (b - a) * (k + 0.5) / 4, 2, c, cv::FILLED, cv::LINE_AA);
                   });
    }
    if (track.sightings_dropped > 0) legend.note(format("(%llu more not kept)", static_cast<unsigned long long>(track.sightings_dropped)));
  }
  legend.heading("Field");
  legend.note(fit(f.name + (f.walled ? ", walled" : ""), 0.4, width));
  if (!f.poles.empty()) legend.note(format("%zu poles (rings: segments, bottom outside)", f.poles.size()));
  if (board.world.has("other_robots") && !board.world.points("other_robots").empty()) {
    const std::size_t n = board.world.points("other_robots").size();
    legend.note(format("%zu other robot%s standing (dark disc%s)", n, n == 1 ? "" : "s", n == 1 ? "" : "s"));
  }
  if (!f.beacons.empty()) legend.note(format("%zu beacons", f.beacons.size()));
  if (!f.coded_landmarks.empty()) legend.note(format("%zu QR landmarks (plate, tick: its face)", f.coded_landmarks.size()));
  if (!f.corners.empty()) legend.note(format("%zu line corners (ERSOW's L)", f.corners.size()));
  if (f.grid) legend.note(format("grid: %.0f cm blocks (AVBSLS)", 100.0 * f.grid->block_m));
  if (track.empty()) legend.note("no track: run with --plot to keep one");
}

}  // namespace

double tick_step(double span, int wanted) {
  const double raw = span / wanted;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0}) {
    if (m * p >= raw) return m * p;
  }
  return 10.0 * p;
}

field::Rgb truth_colour() { return {20, 20, 20}; }

field::Rgb method_colour(std::size_t n) {
  // Tableau's palette, without its green (the carpet) and grey (the walls).
  static constexpr std::array<field::Rgb, 7> palette = {{{31, 119, 180},
                                                         {230, 110, 0},
                                                         {148, 103, 189},
                                                         {214, 39, 40},
                                                         {140, 86, 75},
                                                         {227, 119, 194},
                                                         {23, 160, 180}}};
  return palette[n % palette.size()];
}

RunPlot plot_run(const boards::RunSummary& s, const boards::Board& board, const RunPlotOptions& o) {
  const auto& f = board.field.model;
  const auto& track = s.track;
  cv::Mat img(o.height_px, o.width_px, CV_8UC3, kBackground);  // channels in RGB order throughout
  const int legend_x = o.width_px - kLegendWidth;
  const cv::Rect panel(kAxisLeft, kTitleBand + 26, legend_x - kAxisLeft - 24, o.height_px - kTitleBand - 26 - kAxisBottom);
  const View v = fit_view(track, f, panel);
  int ellipses_drawn = 0, ellipses_too_wide = 0;

  draw_field(img, v, f);
  draw_other_robots(img, v, board);
  draw_sightings(img, v, track, f);
  // The compared methods under the acted-on one.
  for (std::size_t i = track.methods.size(); i-- > 0;) {
    std::vector<cv::Point> pts;
    for (const auto& e : track.methods[i].poses) pts.push_back(v.px(e.pose.x_m, e.pose.y_m));
    const auto dash = dash_of(i);
    path(img, pts, scalar(method_colour(i)), 2, dash[0], dash[1]);
  }
  if (!track.methods.empty() && !track.t_s.empty()) {
    const auto& acted = track.methods[0];
    const auto colour = scalar(method_colour(0));
    double next = track.t_s.front();
    Translucent fill(img, 0.18);
    for (std::size_t k = 0; k < track.t_s.size(); ++k) {
      if (track.t_s[k] + 1e-9 < next) continue;
      next = track.t_s[k] + o.ellipse_interval_s;
      const auto el = ellipse_of(acted.poses[k], o.ellipse_confidence);
      if (!el) continue;  // no covariance
      if (el->semi_major > ellipse_limit_m(f)) {
        ++ellipses_too_wide;  // they would hide the field; counted in the legend
        continue;
      }
      draw_ellipse(fill.layer(), v, *el, colour, cv::FILLED);
      draw_ellipse(img, v, *el, colour, 1);
      ++ellipses_drawn;
    }
  }
  if (!track.truth.empty()) {
    const auto colour = scalar(truth_colour());
    const auto& start = track.truth.front();
    cv::circle(img, v.px(start.x_m, start.y_m), 7 * static_cast<int>(kSub), cv::Scalar(255, 255, 255), cv::FILLED,
               cv::LINE_AA, kShift);
    cv::circle(img, v.px(start.x_m, start.y_m), 7 * static_cast<int>(kSub), colour, 2, cv::LINE_AA, kShift);
    std::vector<cv::Point> pts;
    for (const auto& p : track.truth) pts.push_back(v.px(p.x_m, p.y_m));
    path(img, pts, colour, 2, 0, 0);
    robot_marker(img, v, track.truth.back(), colour);
  } else if (!track.methods.empty() && !track.methods[0].poses.empty()) {
    robot_marker(img, v, track.methods[0].poses.back().pose, scalar(method_colour(0)));
  }
  // What was drawn past the shown area (a drifting estimate, a wide ellipse) is cut off.
  const auto bl = v.whole(v.x_min, v.y_min), tr = v.whole(v.x_max, v.y_max);
  cv::rectangle(img, cv::Point(0, 0), cv::Point(o.width_px, tr.y - 1), kBackground, cv::FILLED);
  cv::rectangle(img, cv::Point(0, bl.y + 1), cv::Point(o.width_px, o.height_px), kBackground, cv::FILLED);
  cv::rectangle(img, cv::Point(0, 0), cv::Point(bl.x - 1, o.height_px), kBackground, cv::FILLED);
  cv::rectangle(img, cv::Point(tr.x + 1, 0), cv::Point(o.width_px, o.height_px), kBackground, cv::FILLED);
  draw_axes(img, v);

  // The title: the board, then the run.
  const std::string title = board.name.empty() ? s.board : board.name + ": " + board.description;
  text(img, fit(title, 0.72, o.width_px - 40, 2), cv::Point(20, 30), 0.72, kInk, 2);
  const auto run = format("%s   seed %llu   %.1f s (%s time)   %s   trace %s", s.board.c_str(),
                          static_cast<unsigned long long>(s.seed), s.duration_s, s.time_mode.c_str(), f.name.c_str(),
                          s.trace_hash.substr(0, 12).c_str());
  text(img, fit(run, 0.46, o.width_px - 40), cv::Point(20, 54), 0.46, kMutedInk);
  cv::line(img, cv::Point(legend_x - 8, kTitleBand + 12), cv::Point(legend_x - 8, o.height_px - 16),
           cv::Scalar(225, 225, 225), 1);
  draw_legend(img, legend_x + 8, kLegendWidth - 24, s, board, o, ellipses_drawn, ellipses_too_wide);
  text(img, "scale", cv::Point(legend_x + 8, o.height_px - 52), 0.42, kMutedInk);
  draw_scale_bar(img, v, cv::Point(legend_x + 8, o.height_px - 30), kLegendWidth - 120);

  RunPlot out;
  out.width_px = o.width_px;
  out.height_px = o.height_px;
  out.frame = v.frame;
  out.rgb.assign(img.data, img.data + img.total() * img.elemSize());
  return out;
}

std::string write_run_plot(const std::filesystem::path& png, const boards::RunSummary& summary,
                           const boards::Board& board, const RunPlotOptions& options) {
  const auto p = plot_run(summary, board, options);
  return image::write_png_rgb(png, p.rgb, static_cast<std::uint32_t>(p.width_px), static_cast<std::uint32_t>(p.height_px),
                              image::PngCompression::deflate);
}

}  // namespace touchline::plot
