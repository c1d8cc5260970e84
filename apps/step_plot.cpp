#include "step_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "touchline/plot/run_plot.hpp"

namespace touchline::apps {

namespace {

using plot::tick_step;

constexpr double kWidth = 760, kLeft = 70, kRight = 20, kPlotWidth = kWidth - kLeft - kRight;

std::string num(double v) {
  if (std::abs(v) < 1e-12) v = 0.0;  // no "-0" on an axis
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

struct Panel {
  double top, height, y_min, y_max, t_min, t_max;
  double x(double t) const { return kLeft + (t - t_min) / (t_max - t_min) * kPlotWidth; }
  double y(double v) const { return top + height - (v - y_min) / (y_max - y_min) * height; }
};

void axes(std::string& svg, const Panel& p, const std::string& label, bool time_labels) {
  svg += "<rect x='" + num(kLeft) + "' y='" + num(p.top) + "' width='" + num(kPlotWidth) + "' height='" +
         num(p.height) + "' fill='white' stroke='#888'/>\n";
  const double ys = tick_step(p.y_max - p.y_min, 5);
  for (double v = std::ceil(p.y_min / ys) * ys; v <= p.y_max + 1e-9; v += ys) {
    if (std::abs(v) < 1e-9 * ys) v = 0.0;
    svg += "<line x1='" + num(kLeft) + "' x2='" + num(kLeft + kPlotWidth) + "' y1='" + num(p.y(v)) + "' y2='" +
           num(p.y(v)) + "' stroke='#eee'/>\n";
    svg += "<text x='" + num(kLeft - 6) + "' y='" + num(p.y(v) + 4) + "' text-anchor='end'>" + num(v) + "</text>\n";
  }
  const double ts = tick_step(p.t_max - p.t_min, 8);
  for (double t = std::ceil(p.t_min / ts) * ts; t <= p.t_max + 1e-9; t += ts) {
    svg += "<line x1='" + num(p.x(t)) + "' x2='" + num(p.x(t)) + "' y1='" + num(p.top) + "' y2='" +
           num(p.top + p.height) + "' stroke='#eee'/>\n";
    if (time_labels) {
      svg += "<text x='" + num(p.x(t)) + "' y='" + num(p.top + p.height + 16) + "' text-anchor='middle'>" + num(t) +
             "</text>\n";
    }
  }
  svg += "<text x='16' y='" + num(p.top + p.height / 2) + "' transform='rotate(-90 16 " + num(p.top + p.height / 2) +
         ")' text-anchor='middle'>" + label + "</text>\n";
}

void line(std::string& svg, const Panel& p, const std::vector<double>& t, const std::vector<double>& v,
          const char* colour, const char* dash) {
  svg += "<polyline fill='none' stroke='" + std::string(colour) + "' stroke-width='1.5'" +
         (dash[0] ? " stroke-dasharray='" + std::string(dash) + "'" : std::string()) + " points='";
  for (std::size_t i = 0; i < t.size(); ++i) svg += num(p.x(t[i])) + "," + num(p.y(v[i])) + " ";
  svg += "'/>\n";
}

}  // namespace

std::string step_plot_svg(const control::StepTrace& trace, const std::string& title) {
  const double t_min = trace.t_s.empty() ? 0.0 : trace.t_s.front();
  const double t_max = trace.t_s.empty() ? 1.0 : std::max(trace.t_s.back(), t_min + 1e-3);
  double lo = 0.0, hi = 0.0;
  for (std::size_t i = 0; i < trace.t_s.size(); ++i) {
    lo = std::min({lo, trace.speed_rad_s[i], trace.target_rad_s[i]});
    hi = std::max({hi, trace.speed_rad_s[i], trace.target_rad_s[i]});
  }
  const double pad = std::max(0.05 * (hi - lo), 1e-3);
  const Panel speed{40, 300, lo - pad, hi + pad, t_min, t_max};
  const Panel duty{380, 140, -1.05, 1.05, t_min, t_max};

  std::string svg = "<svg xmlns='http://www.w3.org/2000/svg' width='" + num(kWidth) +
                    "' height='570' font-family='sans-serif' font-size='12'>\n<rect width='100%' height='100%' "
                    "fill='#fafafa'/>\n";
  svg += "<text x='" + num(kLeft) + "' y='24' font-size='15'>" + title + "</text>\n";
  axes(svg, speed, "wheel speed, rad/s", false);
  axes(svg, duty, "duty", true);
  line(svg, speed, trace.t_s, trace.target_rad_s, "#d62728", "6,4");
  line(svg, speed, trace.t_s, trace.speed_rad_s, "#1f77b4", "");
  line(svg, duty, trace.t_s, trace.duty, "#2ca02c", "");
  svg += "<text x='" + num(kLeft + kPlotWidth / 2) + "' y='560' text-anchor='middle'>seconds from the step</text>\n";
  const auto& m = trace.metrics;
  char metrics[160];
  std::snprintf(metrics, sizeof metrics, "rise %.3f s, overshoot %.1f %%, steady error %.2f %%", m.rise_time_s,
                100.0 * m.overshoot_fraction, 100.0 * m.steady_state_error_fraction);
  // The legend sits right of the step, halfway up: a step response leaves that empty.
  const double lx = kLeft + 0.3 * kPlotWidth, ly = speed.top + 0.6 * speed.height;
  svg += "<rect x='" + num(lx - 8) + "' y='" + num(ly - 16) + "' width='330' height='48' fill='white' stroke='#ccc'/>\n";
  svg += "<text x='" + num(lx) + "' y='" + num(ly) + "' fill='#d62728'>- - set point</text>\n";
  svg += "<text x='" + num(lx + 100) + "' y='" + num(ly) + "' fill='#1f77b4'>measured speed</text>\n";
  svg += "<text x='" + num(lx + 220) + "' y='" + num(ly) + "' fill='#2ca02c'>duty (below)</text>\n";
  svg += "<text x='" + num(lx) + "' y='" + num(ly + 20) + "'>" + metrics + "</text>\n";
  svg += "</svg>\n";
  return svg;
}

}  // namespace touchline::apps
