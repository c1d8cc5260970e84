#include "touchline/vision/radial_distance_fit.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <numbers>
#include <numeric>
#include <opencv2/core.hpp>
#include <sstream>
#include <stdexcept>

#include "touchline/vision/csv_numbers.hpp"

namespace touchline::vision {

std::string_view radial_form_name(RadialForm form) {
  switch (form) {
    case RadialForm::linear: return "linear";
    case RadialForm::polynomial: return "polynomial";
    case RadialForm::exponential: return "exponential";
    case RadialForm::model_height: return "model_height";
    case RadialForm::model_height_scale: return "model_height_scale";
  }
  return "?";
}

int RadialCurve::parameters() const {
  switch (form) {
    case RadialForm::linear:
    case RadialForm::polynomial: return degree + 1;
    case RadialForm::exponential: return 3;
    case RadialForm::model_height: return 1;
    case RadialForm::model_height_scale: return 2;
  }
  return 0;
}

std::optional<double> RadialCurve::formula_m(double r) const {
  if (!std::isfinite(r)) return std::nullopt;
  const double x = (r - x_mid_px) / x_half_px;
  double d = 0.0;
  switch (form) {
    case RadialForm::linear:
    case RadialForm::polynomial:
      for (int k = degree; k >= 0; --k) d = d * x + c[static_cast<std::size_t>(k)];  // Horner
      break;
    case RadialForm::exponential: d = c[0] * std::exp(c[1] * x) + c[2]; break;
    case RadialForm::model_height:
    case RadialForm::model_height_scale: {
      const auto a = mirror ? mirror->ray_angle_rad(c[1] * r) : std::nullopt;
      if (!a || !(*a < std::numbers::pi / 2)) return std::nullopt;
      d = c[0] * std::tan(*a);
      break;
    }
  }
  if (!std::isfinite(d)) return std::nullopt;
  return d;
}

std::optional<double> RadialCurve::distance_m(double r) const {
  if (!(r >= min_radius_px && r <= max_radius_px)) return std::nullopt;
  return formula_m(r);
}

std::string RadialCurve::describe() const {
  char buf[256];
  switch (form) {
    case RadialForm::linear: {
      const double b = c[1] / x_half_px, a = c[0] - b * x_mid_px;  // back to r from x
      std::snprintf(buf, sizeof buf, "d = %.6g + %.6g r", a, b);
      return buf;
    }
    case RadialForm::polynomial: {
      std::string s = "d = ";
      for (int k = 0; k <= degree; ++k) {
        std::snprintf(buf, sizeof buf, "%s%.6g x^%d", k == 0 ? "" : " + ", c[static_cast<std::size_t>(k)], k);
        s += buf;
      }
      std::snprintf(buf, sizeof buf, ", x = (r - %.6g) / %.6g", x_mid_px, x_half_px);
      return s + buf;
    }
    case RadialForm::exponential:
      std::snprintf(buf, sizeof buf, "d = %.6g exp(%.6g x) + %.6g, x = (r - %.6g) / %.6g", c[0], c[1], c[2], x_mid_px,
                    x_half_px);
      return buf;
    case RadialForm::model_height:
    case RadialForm::model_height_scale:
      std::snprintf(buf, sizeof buf, "d = %.6g tan(theta(%.6g r))", c[0], c[1]);
      return buf;
  }
  return "?";
}

namespace {

std::string num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

std::string sample_text(std::size_t index, const RadialSample& s) {  // 1-based, as in a file
  return "sample " + std::to_string(index + 1) + " (r = " + num(s.radius_px) + " px, d = " + num(s.distance_m) + " m)";
}

// Least squares for the columns `basis(x)` (n rows, m columns), through OpenCV's SVD solve
// (a few columns; exact to rounding however the columns correlate).
std::optional<std::vector<double>> least_squares(std::span<const RadialSample> s, int m,
                                                 const std::function<void(double r, double* row)>& basis) {
  cv::Mat a(static_cast<int>(s.size()), m, CV_64F), y(static_cast<int>(s.size()), 1, CV_64F), out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    basis(s[i].radius_px, a.ptr<double>(static_cast<int>(i)));
    y.at<double>(static_cast<int>(i)) = s[i].distance_m;
  }
  if (!cv::solve(a, y, out, cv::DECOMP_SVD)) return std::nullopt;
  std::vector<double> c(static_cast<std::size_t>(m));
  for (int k = 0; k < m; ++k) {
    c[static_cast<std::size_t>(k)] = out.at<double>(k);
    if (!std::isfinite(c[static_cast<std::size_t>(k)])) return std::nullopt;
  }
  return c;
}

double rmse(const RadialCurve& curve, std::span<const RadialSample> s) {
  double sum = 0.0;
  for (const auto& x : s) {
    const auto d = curve.formula_m(x.radius_px);
    if (!d) return std::numeric_limits<double>::infinity();
    sum += (*d - x.distance_m) * (*d - x.distance_m);
  }
  return std::sqrt(sum / static_cast<double>(s.size()));
}

// The minimum of f over [lo, hi]: the best of `grid` even steps, then golden-section
// search between its neighbours. f may be infinite where a parameter is infeasible.
double minimise(const std::function<double(double)>& f, double lo, double hi, int grid) {
  double best = lo, best_f = f(lo);
  const double step = (hi - lo) / grid;
  for (int i = 1; i <= grid; ++i) {
    const double p = lo + step * i;
    const double v = f(p);
    if (v < best_f) best = p, best_f = v;
  }
  double a = std::max(lo, best - step), b = std::min(hi, best + step);
  const double g = (std::sqrt(5.0) - 1.0) / 2.0;
  double p1 = b - g * (b - a), p2 = a + g * (b - a), f1 = f(p1), f2 = f(p2);
  for (int i = 0; i < 60; ++i) {
    if (f1 < f2) {
      b = p2, p2 = p1, f2 = f1, p1 = b - g * (b - a), f1 = f(p1);
    } else {
      a = p1, p1 = p2, f1 = f2, p2 = a + g * (b - a), f2 = f(p2);
    }
  }
  const double p = f1 < f2 ? p1 : p2;
  return std::min(f1, f2) <= best_f ? p : best;
}

// Increasing over the curve's span (64 even steps)? A fitted polynomial may turn back
// between the samples, which no mirror does.
bool increasing(const RadialCurve& curve, double lo, double hi) {
  std::optional<double> prev;
  for (int i = 0; i <= 64; ++i) {
    const auto d = curve.formula_m(lo + (hi - lo) * i / 64.0);
    if (!d || (prev && !(*d > *prev))) return false;
    prev = d;
  }
  return true;
}

// One form fitted to `s` (sorted by radius); nullopt with `why` set when it cannot be.
std::optional<RadialCurve> fit_form(RadialForm form, int degree, std::span<const RadialSample> s,
                                    const RadialFitConfig& config, const std::shared_ptr<const OmniGroundModel>& mirror,
                                    std::string& why) {
  RadialCurve curve;
  curve.form = form;
  curve.degree = degree;
  const double lo = s.front().radius_px, hi = s.back().radius_px;
  curve.x_mid_px = 0.5 * (lo + hi);
  curve.x_half_px = 0.5 * (hi - lo);
  curve.min_radius_px = lo;
  curve.max_radius_px = hi;
  const double mid = curve.x_mid_px, half = curve.x_half_px;
  switch (form) {
    case RadialForm::linear:
    case RadialForm::polynomial: {
      const auto c = least_squares(s, degree + 1, [&](double r, double* row) {
        const double x = (r - mid) / half;
        double p = 1.0;
        for (int k = 0; k <= degree; ++k, p *= x) row[k] = p;
      });
      if (!c) {
        why = "the least-squares solve failed";
        return std::nullopt;
      }
      std::copy(c->begin(), c->end(), curve.c.begin());
      break;
    }
    case RadialForm::exponential: {
      // For a fixed b, a and c are linear least squares; b by a 1-D search. |b| up to 20
      // over x in [-1, 1] is a growth of e^40 across the samples, far more than any mirror.
      auto solve = [&](double b) { return least_squares(s, 2, [&](double r, double* row) {
                                     row[0] = std::exp(b * (r - mid) / half);
                                     row[1] = 1.0;
                                   }); };
      auto cost = [&](double b) {
        if (std::abs(b) < 1e-6) return std::numeric_limits<double>::infinity();  // a line: no exponential
        const auto ac = solve(b);
        if (!ac || !((*ac)[0] * b > 0.0)) return std::numeric_limits<double>::infinity();  // decreasing
        RadialCurve t = curve;
        t.c = {(*ac)[0], b, (*ac)[1]};
        return rmse(t, s);
      };
      const double bp = minimise(cost, 1e-3, 20.0, 200), bn = minimise(cost, -20.0, -1e-3, 200);
      const double b = cost(bp) <= cost(bn) ? bp : bn;
      const auto ac = solve(b);
      if (!std::isfinite(cost(b)) || !ac) {
        why = "no increasing exponential fits the samples";
        return std::nullopt;
      }
      curve.c = {(*ac)[0], b, (*ac)[1]};
      break;
    }
    case RadialForm::model_height:
    case RadialForm::model_height_scale: {
      curve.mirror = mirror;
      // For a fixed scale s, h = sum(t d) / sum(t^2) with t = tan(theta(s r)).
      auto height = [&](double scale) -> std::optional<double> {
        double td = 0.0, tt = 0.0;
        for (const auto& x : s) {
          const auto a = mirror->ray_angle_rad(scale * x.radius_px);
          if (!a || !(*a < std::numbers::pi / 2)) return std::nullopt;
          const double t = std::tan(*a);
          td += t * x.distance_m;
          tt += t * t;
        }
        if (!(tt > 0.0) || !(td > 0.0)) return std::nullopt;
        return td / tt;
      };
      auto cost = [&](double log_scale) {
        const double scale = std::exp(log_scale);
        const auto h = height(scale);
        if (!h) return std::numeric_limits<double>::infinity();
        RadialCurve t = curve;
        t.c = {*h, scale};
        return rmse(t, s);
      };
      double scale = 1.0;
      if (form == RadialForm::model_height_scale) {
        const double l = std::log(std::max(config.max_radial_scale, 1.0 + 1e-9));
        scale = std::exp(minimise(cost, -l, l, 240));
      }
      const auto h = height(scale);
      if (!h) {
        why = "a sample's radius lies outside the nominal mirror's floor ring (inner " + num(mirror->inner_radius_px()) +
              " px to " + num(mirror->floor_limit_radius_px()) + " px) at every scale tried";
        return std::nullopt;
      }
      curve.c = {*h, scale};
      curve.min_radius_px = mirror->inner_radius_px() / scale;
      curve.max_radius_px = std::nextafter(mirror->floor_limit_radius_px() / scale, 0.0);
      break;
    }
  }
  if (!increasing(curve, lo, hi)) {
    why = "the fitted curve does not increase over the samples' span";
    return std::nullopt;
  }
  return curve;
}

// The form fitted to all samples, with its held-out errors: each distance's samples (one
// calibration station, often several bearings in one frame) predicted by the form fitted
// to the other distances' samples. Leaving out one sample of a station would let its
// siblings at the same distance vouch for it.
std::optional<RadialCurve> scored(RadialForm form, int degree, std::span<const RadialSample> s,
                                  const RadialFitConfig& config, const std::shared_ptr<const OmniGroundModel>& mirror,
                                  std::string& why) {
  auto curve = fit_form(form, degree, s, config, mirror, why);
  if (!curve) return std::nullopt;
  curve->fit_rmse_m = rmse(*curve, s);
  std::vector<double> stations;
  for (const auto& x : s) stations.push_back(x.distance_m);
  std::sort(stations.begin(), stations.end());
  stations.erase(std::unique(stations.begin(), stations.end()), stations.end());
  std::vector<RadialSample> rest;
  rest.reserve(s.size());
  double sum = 0.0, worst = 0.0;
  for (const double station : stations) {
    rest.clear();
    for (const auto& x : s) {
      if (x.distance_m != station) rest.push_back(x);
    }
    std::string fold_why;
    const auto fold = fit_form(form, degree, rest, config, mirror, fold_why);
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s[i].distance_m != station) continue;
      const auto d = fold ? fold->formula_m(s[i].radius_px) : std::nullopt;
      if (!d) {
        why = "without the samples at " + num(station) + " m, " + (fold ? "the fit has no value at " + num(s[i].radius_px) + " px" : fold_why);
        return std::nullopt;
      }
      const double e = *d - s[i].distance_m;
      sum += e * e;
      worst = std::max(worst, std::abs(e));
    }
  }
  curve->heldout_rmse_m = std::sqrt(sum / static_cast<double>(s.size()));
  curve->heldout_max_m = worst;
  return curve;
}

}  // namespace

RadialDistanceFit RadialDistanceFit::fit(std::span<const RadialSample> samples, const RadialFitConfig& config,
                                         std::shared_ptr<const OmniGroundModel> mirror) {
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const auto& x = samples[i];
    if (!(x.radius_px > 0.0) || !std::isfinite(x.radius_px) || !(x.distance_m > 0.0) || !std::isfinite(x.distance_m)) {
      throw std::invalid_argument("radial fit: " + sample_text(i, x) +
                                  ": expected a positive, finite radius and distance");
    }
  }
  if (config.max_polynomial_degree < 2 || config.max_polynomial_degree > 7) {
    throw std::invalid_argument("radial fit: the polynomial's maximum degree must be 2 to 7, found " +
                                std::to_string(config.max_polynomial_degree));
  }
  if (!(config.radius_tolerance_px >= 0.0) || !std::isfinite(config.radius_tolerance_px)) {
    throw std::invalid_argument("radial fit: the radius tolerance must be zero or positive, found " +
                                num(config.radius_tolerance_px) + " px");
  }
  // Sorted by distance (ties by radius): a farther sample may be seen at most the
  // tolerance nearer the centre than any nearer one, else the data run backwards.
  std::vector<std::size_t> order(samples.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return samples[a].distance_m != samples[b].distance_m ? samples[a].distance_m < samples[b].distance_m
                                                          : samples[a].radius_px < samples[b].radius_px;
  });
  std::optional<std::size_t> widest;  // the largest radius among the strictly nearer samples
  std::size_t group_start = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const auto j = order[k];
    if (k > 0 && samples[j].distance_m != samples[order[k - 1]].distance_m) {
      for (std::size_t g = group_start; g < k; ++g) {
        if (!widest || samples[order[g]].radius_px > samples[*widest].radius_px) widest = order[g];
      }
      group_start = k;
    }
    if (widest && samples[j].radius_px < samples[*widest].radius_px - config.radius_tolerance_px) {
      throw std::invalid_argument("radial fit: not monotone: " + sample_text(j, samples[j]) + " is farther than " +
                                  sample_text(*widest, samples[*widest]) + " but seen more than " +
                                  num(config.radius_tolerance_px) +
                                  " px nearer the centre; the distance must grow with the radius");
    }
  }
  std::vector<RadialSample> s(samples.size());
  for (std::size_t k = 0; k < order.size(); ++k) s[k] = samples[order[k]];
  std::size_t stations = 0;  // distinct distances
  for (std::size_t k = 0; k < s.size(); ++k) stations += k == 0 || s[k].distance_m != s[k - 1].distance_m;
  if (stations < kMinDistances) {
    throw std::invalid_argument("radial fit: " + std::to_string(samples.size()) + " samples at " +
                                std::to_string(stations) + " distinct distances; at least " +
                                std::to_string(kMinDistances) +
                                " distances are needed (the linear form, one distance held out, needs 3)");
  }
  // The fits below want the samples in radius order (the span is the first and last).
  std::stable_sort(s.begin(), s.end(), [](const RadialSample& a, const RadialSample& b) { return a.radius_px < b.radius_px; });
  if (!(s.back().radius_px > s.front().radius_px)) {
    throw std::invalid_argument("radial fit: all samples are at one radius (" + num(s.front().radius_px) + " px)");
  }

  RadialDistanceFit out;
  auto add = [&](RadialForm form, int degree, int parameters) {
    const std::string name = std::string(radial_form_name(form)) +
                             (form == RadialForm::polynomial ? " degree " + std::to_string(degree) : "");
    if (stations < static_cast<std::size_t>(parameters) + 2) {  // each fold over-determined
      out.skipped_.push_back(name + ": " + std::to_string(stations) + " distances; held out, it needs " +
                             std::to_string(parameters + 2));
      return std::optional<RadialCurve>{};
    }
    std::string why;
    auto curve = scored(form, degree, s, config, mirror, why);
    if (!curve) out.skipped_.push_back(name + ": " + why);
    return curve;
  };

  if (auto c = add(RadialForm::linear, 1, 2)) out.curves_.push_back(*c);
  std::optional<RadialCurve> best_poly;
  for (int degree = 2; degree <= config.max_polynomial_degree; ++degree) {
    auto c = add(RadialForm::polynomial, degree, degree + 1);
    if (c && (!best_poly || c->heldout_rmse_m < best_poly->heldout_rmse_m)) best_poly = c;
  }
  if (best_poly) out.curves_.push_back(*best_poly);
  if (auto c = add(RadialForm::exponential, 1, 3)) out.curves_.push_back(*c);
  if (mirror) {
    if (auto c = add(RadialForm::model_height, 1, 1)) out.curves_.push_back(*c);
    if (auto c = add(RadialForm::model_height_scale, 1, 2)) out.curves_.push_back(*c);
  } else {
    out.skipped_.emplace_back("model_height, model_height_scale: no nominal mirror model given");
  }
  if (out.curves_.empty()) {
    std::string all;
    for (const auto& w : out.skipped_) all += "\n  " + w;
    throw std::invalid_argument("radial fit: no form could be fitted:" + all);
  }
  for (std::size_t i = 1; i < out.curves_.size(); ++i) {
    if (out.curves_[i].heldout_rmse_m < out.curves_[out.best_].heldout_rmse_m) out.best_ = i;
  }
  return out;
}

const RadialCurve* RadialDistanceFit::curve(RadialForm form) const {
  for (const auto& c : curves_) {
    if (c.form == form) return &c;
  }
  return nullptr;
}

std::vector<RadialSample> read_radial_samples(const std::filesystem::path& path) {
  std::vector<RadialSample> out;
  for (const auto& row : read_csv_numbers(path, {"radius_px", "distance_m"})) {
    if (!row.cells[0] || !row.cells[1]) {
      throw std::runtime_error(path.string() + ":" + std::to_string(row.line) + ": expected a positive number, found ''");
    }
    out.push_back({*row.cells[0], *row.cells[1]});
  }
  return out;
}

}  // namespace touchline::vision
