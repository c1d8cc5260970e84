// The run's track (RunOptions::keep_track) and its picture (touchline::plot): what the
// track holds after a short run of the default board, that keeping it changes nothing in
// the run, and that the PNG shows the truth where the robot went, for every sample board.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "png_decode.hpp"
#include "temp_board.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/robot.hpp"
#include "touchline/field/field.hpp"
#include "touchline/plot/run_plot.hpp"

namespace boards = touchline::boards;
namespace plot = touchline::plot;
using touchline::testing::source_dir;

namespace {

boards::Board board_named(const std::string& name) {
  return boards::load_board(source_dir() / "boards" / (name + ".toml"));
}

boards::RunSummary run(const boards::Board& board, double seconds, bool keep_track) {
  boards::RunOptions o;
  o.duration_s = seconds;
  o.seed = 1;
  o.keep_track = keep_track;
  return boards::run_robot(board, o);
}

std::array<std::uint8_t, 3> rgb_of(const touchline::field::Rgb& c) { return {c.r, c.g, c.b}; }

std::array<std::uint8_t, 3> pixel(const plot::RunPlot& p, int x, int y) {
  const std::size_t i = (static_cast<std::size_t>(y) * p.width_px + x) * 3;
  return {p.rgb[i], p.rgb[i + 1], p.rgb[i + 2]};
}

// The share of the truth's samples (past the start marker) whose pixel is the truth's colour.
double truth_pixels_share(const plot::RunPlot& p, const boards::RunTrack& track) {
  std::size_t hits = 0, checked = 0;
  const auto& start = track.truth.front();
  for (const auto& t : track.truth) {
    if (std::hypot(t.x_m - start.x_m, t.y_m - start.y_m) * p.frame.scale_px_per_m < 12.0) continue;
    const auto at = p.frame.to_px(t.x_m, t.y_m);
    ++checked;
    if (pixel(p, static_cast<int>(std::lround(at[0])), static_cast<int>(std::lround(at[1]))) ==
        rgb_of(plot::truth_colour())) {
      ++hits;
    }
  }
  return checked == 0 ? 0.0 : static_cast<double>(hits) / static_cast<double>(checked);
}

std::size_t pixels_of(const plot::RunPlot& p, const touchline::field::Rgb& c) {
  std::size_t n = 0;
  for (std::size_t i = 0; i + 2 < p.rgb.size(); i += 3) n += p.rgb[i] == c.r && p.rgb[i + 1] == c.g && p.rgb[i + 2] == c.b;
  return n;
}

}  // namespace

TEST(RunTrack, HoldsASampleEveryIntervalOfEveryComparedMethod) {
  const auto board = board_named("sim");
  const auto s = run(board, 4.0, true);
  const auto& t = s.track;
  EXPECT_DOUBLE_EQ(t.interval_s, 0.1);
  // Ticks 0, 20, ..., 780 of 800 are due; those before every method has published (the
  // fused filter waits for the odometry's first step) are left out.
  ASSERT_FALSE(t.t_s.empty());
  EXPECT_GT(t.t_s.front(), 0.0);
  EXPECT_LE(t.t_s.front(), 0.2);
  EXPECT_DOUBLE_EQ(t.t_s.back(), 3.9);
  const auto n = static_cast<std::size_t>(std::lround((3.9 - t.t_s.front()) / 0.1)) + 1;
  ASSERT_EQ(t.t_s.size(), n);
  for (std::size_t i = 1; i < n; ++i) EXPECT_NEAR(t.t_s[i] - t.t_s[i - 1], 0.1, 1e-9);
  EXPECT_EQ(t.truth.size(), n);
  EXPECT_EQ(t.samples_dropped, 0u);
  // The methods the summary scores, in its order, each with a pose per sample.
  ASSERT_EQ(t.methods.size(), s.localization.methods.size());
  for (std::size_t i = 0; i < t.methods.size(); ++i) {
    EXPECT_EQ(t.methods[i].name, s.localization.methods[i].name);
    EXPECT_EQ(t.methods[i].poses.size(), n);
  }
  EXPECT_EQ(t.methods[0].name, "fused");
  // The truth's samples trace the path the summary measured (a polyline of chords is a
  // little shorter than the path).
  double length = 0.0;
  for (std::size_t i = 1; i < t.truth.size(); ++i) {
    length += std::hypot(t.truth[i].x_m - t.truth[i - 1].x_m, t.truth[i].y_m - t.truth[i - 1].y_m);
  }
  EXPECT_LT(length, s.distance_driven_m);
  EXPECT_GT(length, 0.9 * s.distance_driven_m);
  // The fused estimate stays near the truth (its RMSE is a few cm).
  for (std::size_t i = 0; i < t.truth.size(); ++i) {
    const auto& e = t.methods[0].poses[i].pose;
    EXPECT_LT(std::hypot(e.x_m - t.truth[i].x_m, e.y_m - t.truth[i].y_m), 0.2) << "sample " << i;
  }
}

TEST(RunTrack, SightingsAreTheGoalCornersWhereTheFramesPutThem) {
  const auto board = board_named("sim");
  const auto s = run(board, 4.0, true);
  const auto& f = board.field.model;
  ASSERT_FALSE(s.track.sightings.empty());
  std::size_t located = 0;
  for (const auto& l : s.track.sightings) {
    ASSERT_EQ(l.kind, touchline::field::LandmarkKind::goal);  // the Ball Blaster field has only goals
    ASSERT_LT(l.index, f.goals.size());
    EXPECT_GE(l.t_s, 0.0);
    EXPECT_LE(l.t_s, 4.0);
    if (!l.located) continue;
    ++located;
    const auto mouth = touchline::field::goal_mouth(f.goals[l.index]);
    const auto& corner = l.post == 0 ? mouth.left : mouth.right;
    EXPECT_LT(std::hypot(l.at[0] - corner[0], l.at[1] - corner[1]), 0.25) << "at t = " << l.t_s;
  }
  EXPECT_GT(located, 0u);
  // At most one frame's sightings per interval.
  for (std::size_t i = 1; i < s.track.sightings.size(); ++i) {
    const double dt = s.track.sightings[i].t_s - s.track.sightings[i - 1].t_s;
    EXPECT_TRUE(dt == 0.0 || dt >= 0.0999) << dt;
  }
}

TEST(RunTrack, KeepingItChangesNothingInTheRun) {
  const auto board = board_named("sim");
  const auto with = run(board, 2.0, true);
  const auto without = run(board, 2.0, false);
  EXPECT_EQ(with.trace_hash, without.trace_hash);
  EXPECT_EQ(with.localization.position_rmse_m, without.localization.position_rmse_m);
  EXPECT_TRUE(without.track.empty());
  EXPECT_TRUE(without.track.methods.empty());
}

TEST(RunPlot, TheTruthIsDrawnInItsColourWhereTheRobotWent) {
  const auto board = board_named("sim");
  const auto s = run(board, 4.0, true);
  const auto p = plot::plot_run(s, board);
  ASSERT_EQ(p.width_px, 1200);
  ASSERT_EQ(p.height_px, 800);
  ASSERT_EQ(p.rgb.size(), 1200u * 800u * 3u);
  EXPECT_GE(truth_pixels_share(p, s.track), 0.97);
  // Every method's path shows, and the field's goals in their own colours.
  for (std::size_t i = 0; i < s.track.methods.size(); ++i) {
    EXPECT_GT(pixels_of(p, plot::method_colour(i)), 100u) << s.track.methods[i].name;
  }
  for (const auto& g : board.field.model.goals) {
    const auto at = p.frame.to_px(g.center[0] - 0.5 * g.depth_m * std::cos(g.facing_rad), g.center[1]);
    EXPECT_EQ(pixel(p, static_cast<int>(at[0]), static_cast<int>(at[1])), rgb_of(g.color)) << g.name;
  }
  // Far from the path, the carpet: no truth there.
  const auto corner = p.frame.to_px(0.85, 0.55);
  EXPECT_NE(pixel(p, static_cast<int>(corner[0]), static_cast<int>(corner[1])), rgb_of(plot::truth_colour()));
}

TEST(RunPlot, TheFileIsADeflatedPngOfTheSamePixels) {
  const auto board = board_named("sim");
  const auto s = run(board, 2.0, true);
  touchline::testing::TempBoardDir dir;
  const auto file = dir.path() / "run.png";
  ASSERT_EQ(plot::write_run_plot(file, s, board), "");
  const auto decoded = touchline::testing::decode_png_file(file.string());
  ASSERT_EQ(decoded.error, "");
  EXPECT_EQ(decoded.width, 1200u);
  EXPECT_EQ(decoded.height, 800u);
  EXPECT_EQ(decoded.rgb, plot::plot_run(s, board).rgb);
  EXPECT_LT(std::filesystem::file_size(file), 600'000u);  // stored, it would be 2.9 MB
}

TEST(RunPlot, AnUnwritablePathSaysSo) {
  const auto board = board_named("sim");
  const auto s = run(board, 0.5, true);
  EXPECT_EQ(plot::write_run_plot("/nonexistent/dir/run.png", s, board), "cannot write /nonexistent/dir/run.png");
}

TEST(RunPlot, EverySampleBoardDrawsItsTruth) {
  for (const char* name : {"sim-avbsls", "sim-ersow", "sim-sauro", "sim-sanbot"}) {
    const auto board = board_named(name);
    // Long enough to leave the start: the SAURO and SanBot routes begin with a stop.
    const auto s = run(board, 8.0, true);
    ASSERT_FALSE(s.track.empty()) << name;
    const auto p = plot::plot_run(s, board);
    EXPECT_GE(truth_pixels_share(p, s.track), 0.97) << name;
    EXPECT_GT(pixels_of(p, plot::method_colour(0)), 50u) << name;
  }
}

TEST(RunPlot, WithoutATrackTheFieldAloneIsDrawn) {
  const auto board = board_named("sim");
  const auto s = run(board, 0.5, false);
  const auto p = plot::plot_run(s, board);
  EXPECT_EQ(pixels_of(p, plot::truth_colour()), 0u);
  const auto& yellow = board.field.model.goals[1];
  const auto at = p.frame.to_px(yellow.center[0] + 0.05, yellow.center[1]);
  EXPECT_EQ(pixel(p, static_cast<int>(at[0]), static_cast<int>(at[1])), rgb_of(yellow.color));
}
