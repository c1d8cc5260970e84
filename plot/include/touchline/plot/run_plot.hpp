#pragma once
// The picture of a run (`touchline run --plot FILE.png`): the field as its model holds it
// (carpet, lines, circles, goals, poles, beacons, walls, coded landmarks, line corners, the
// AVBSLS grid), the true path, each compared estimate's path, 95% ellipses of the acted-on
// estimate at intervals, the landmarks the camera saw drawn as faint rays from the true
// pose that saw them, and a legend with each method's errors. docs/plots.md describes it.
//
// Field frame as in field/field.hpp: x to the right, y up, metres; north-up, as a map.

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "touchline/boards/board.hpp"
#include "touchline/boards/robot.hpp"
#include "touchline/field/field.hpp"

namespace touchline::plot {

struct RunPlotOptions {
  int width_px = 1200;
  int height_px = 800;
  double ellipse_interval_s = 2.0;  // between the acted-on estimate's ellipses
  double ellipse_confidence = 0.95;
};

// Where field points land in the picture: px = origin + scale * (x, -y).
struct PlotFrame {
  double scale_px_per_m = 1.0;
  double origin_x_px = 0.0;  // the field's origin
  double origin_y_px = 0.0;
  std::array<double, 2> to_px(double x_m, double y_m) const {
    return {origin_x_px + scale_px_per_m * x_m, origin_y_px - scale_px_per_m * y_m};
  }
};

struct RunPlot {
  int width_px = 0, height_px = 0;
  std::vector<std::uint8_t> rgb;  // rows top to bottom
  PlotFrame frame;
};

// The colours of the paths: the truth's, and the n-th compared method's (the acted-on
// estimate is method 0, as in LocalizationReport::methods).
field::Rgb truth_colour();
field::Rgb method_colour(std::size_t n);

// Draws the run: `summary.track` (RunOptions::keep_track) on `board`'s field. A summary
// without a track draws the field alone, with a note saying so.
RunPlot plot_run(const boards::RunSummary& summary, const boards::Board& board, const RunPlotOptions& options = {});

// Draws it and writes it as a deflated PNG; an empty string on success, else what went wrong.
std::string write_run_plot(const std::filesystem::path& png, const boards::RunSummary& summary,
                           const boards::Board& board, const RunPlotOptions& options = {});

// A round step for axis ticks (1, 2 or 5 times a power of ten) giving about `wanted`
// ticks over `span`.
double tick_step(double span, int wanted);

}  // namespace touchline::plot
