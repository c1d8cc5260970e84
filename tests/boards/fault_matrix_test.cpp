// The fault matrix (issue #12, docs/reliability.md#the-fault-matrix): each fault of the
// simulated devices, injected into the Ball Blaster's match (boards/sim-ballblaster.toml)
// at a fixed time (below) for 3 s, in virtual time. For each: the executive kept its 200 Hz tick without an
// overrun; the fault showed in the device's health at once, with a message naming it; the
// estimate degraded as designed (its error bounded, its covariance widening without the
// landmarks); and the device was back to ok within the time the table states once the
// fault ended. The measured times are printed, for the table in docs/reliability.md.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "board_run.hpp"

namespace boards = touchline::boards;
using ::testing::HasSubstr;
using touchline::testing::run_board_text;
using touchline::testing::sample_board_text;
using touchline::testing::test_name;

namespace {

// Seed 1's match: the robot drives at the yellow goal from the start, its camera on it, and
// scores at 8 s; waits for the ball; and from 26.5 s drives 0.7 m back across the field. A
// camera fault comes at 4 s, while the goal's corners steer the estimate; the others at
// 26.5 s, while the robot drives and the estimate has travel to be uncertain about.
constexpr double kWhileSeeing = 4.0;
constexpr double kWhileDriving = 26.5;
constexpr double kFor = 3.0;   // each fault lasts
constexpr double kRun = 35.0;  // the match

// Keys added after the backend line of a device's table.
std::string with_keys(std::string text, const std::string& role, const std::string& keys) {
  const auto table = text.find("[devices." + role + "]");
  const std::string backend = "backend = \"sim\"\n";
  const auto line = table == std::string::npos ? table : text.find(backend, table);
  if (line == std::string::npos) throw std::logic_error("the board has no simulated " + role);
  return text.insert(line + backend.size(), keys);
}
std::string window(const std::string& fault, double at_s) {
  char keys[160];
  std::snprintf(keys, sizeof keys, "fault_%s_at_s = %.1f\nfault_%s_for_s = %.1f\n", fault.c_str(), at_s,
                fault.c_str(), kFor);
  return keys;
}

struct Row {
  const char* name;
  const char* role;    // the device the fault is in
  double at_s;         // the fault starts
  std::string keys;    // its sim backend's fault keys
  const char* state;   // the health it shows: "degraded" or "failed"
  const char* message; // in the error that changed it
  double show_within_s;     // after the fault starts
  double recover_within_s;  // after the fault ends
  bool widens;              // the estimate loses a source: the goal's corners (no frame, or no head
                            // angles to place one) or the compass's headings
};
void PrintTo(const Row& row, std::ostream* os) { *os << row.name; }

std::vector<Row> rows() {
  return {
      {"camera stall", "head_camera", kWhileSeeing, window("stall", kWhileSeeing), "failed", "head_camera: no frame", 0.3, 1.0, true},
      {"camera disappears", "head_camera", kWhileSeeing, window("disconnect", kWhileSeeing), "failed", "head_camera: the camera is gone", 0.1, 1.0, true},
      {"compass freeze", "compass", kWhileDriving, window("freeze", kWhileDriving), "failed", "compass: no heading for", 0.8, 0.5, true},
      {"silent servo", "pan_tilt", kWhileSeeing, window("silent", kWhileSeeing), "failed", "pan_tilt: no status packet", 0.2, 0.5, true},
      {"servo overload", "pan_tilt", kWhileSeeing, window("overload", kWhileSeeing), "failed", "pan_tilt: servo reports overload", 0.1, 1.0, true},
  };
}

struct Outcome {
  boards::RunSummary summary;
  std::optional<boards::HealthEvent> first;    // the device's first change after the fault starts
  std::optional<double> shown_s, recovered_s;  // after the start, after the end
};

boards::RunSummary match(const std::string& text) { return run_board_text(text, kRun, 1); }

// The same match without a fault, once.
const boards::RunSummary& clean_match() {
  static const boards::RunSummary clean = match(sample_board_text("sim-ballblaster.toml"));
  return clean;
}

Outcome play(const Row& row) {
  Outcome out{match(with_keys(sample_board_text("sim-ballblaster.toml"), row.role, row.keys)), {}, {}, {}};
  for (const auto& e : out.summary.health_events) {
    if (e.role != row.role || e.t_s < row.at_s) continue;
    if (!out.first) {
      out.first = e;
      out.shown_s = e.t_s - row.at_s;
    }
    if (e.to == "ok" && e.t_s >= row.at_s + kFor && !out.recovered_s) out.recovered_s = e.t_s - (row.at_s + kFor);
  }
  return out;
}

// The acted-on estimate's position error and its standard deviation (the larger axis) at `t_s`.
struct AtTime {
  double error_m = 0.0, sigma_m = 0.0;
};
AtTime estimate_at(const boards::RunTrack& track, double t_s) {
  std::size_t i = 0;
  while (i + 1 < track.t_s.size() && track.t_s[i + 1] <= t_s) ++i;
  const auto& e = track.methods.front().poses[i];
  const auto& truth = track.truth[i];
  return {std::hypot(e.pose.x_m - truth.x_m, e.pose.y_m - truth.y_m), std::sqrt(std::max(e.cov(0, 0), e.cov(1, 1)))};
}

class FaultMatrix : public ::testing::TestWithParam<Row> {};

TEST_P(FaultMatrix, ShowsInHealthDegradesAndRecovers) {
  const Row& row = GetParam();
  const auto out = play(row);
  const auto& s = out.summary;
  // The fast rate kept: every tick ran, no task overran.
  EXPECT_EQ(s.ticks, static_cast<std::uint64_t>(kRun / 0.005));
  EXPECT_EQ(s.overruns, 0u);
  EXPECT_FALSE(s.stopped_by_overrun);
  // Shown at once, with what happened.
  ASSERT_TRUE(out.first.has_value()) << row.name << ": no health change of " << row.role;
  EXPECT_EQ(out.first->from, "ok");
  EXPECT_THAT(out.first->message, HasSubstr(row.message));
  bool reached = false;
  for (const auto& e : s.health_events) {
    if (e.role == row.role && e.t_s >= row.at_s && e.t_s < row.at_s + kFor + 0.5 && e.to == row.state) reached = true;
  }
  EXPECT_TRUE(reached) << row.name << ": never " << row.state;
  EXPECT_LE(*out.shown_s, row.show_within_s);
  // Back within the stated time, and still ok at the end.
  ASSERT_TRUE(out.recovered_s.has_value()) << row.name << ": not back to ok";
  EXPECT_LE(*out.recovered_s, row.recover_within_s);
  for (const auto& d : s.devices) {
    if (d.role == row.role) {
      EXPECT_EQ(d.health, "ok") << d.last_error;
    }
  }
  // Degraded as designed: the estimate stays near the truth through the fault and after.
  const auto before = estimate_at(s.track, row.at_s - 0.1);
  const auto during = estimate_at(s.track, row.at_s + kFor - 0.1);
  const auto after = estimate_at(s.track, kRun - 0.2);
  // Without landmarks the covariance does not narrow, and ends the fault well above the
  // clean match's, which kept seeing the goal.
  const auto clean = estimate_at(clean_match().track, row.at_s + kFor - 0.1);
  std::printf("%-18s shown after %.3f s (%s: %s), back to ok %.3f s after; error %.3f / %.3f / %.3f m, "
              "sigma %.3f / %.3f / %.3f m (before / end of fault / end; %.3f m at the fault's end without it)\n",
              row.name, *out.shown_s, out.first->to.c_str(), out.first->message.c_str(), *out.recovered_s,
              before.error_m, during.error_m, after.error_m, before.sigma_m, during.sigma_m, after.sigma_m, clean.sigma_m);
  EXPECT_LT(during.error_m, 0.15) << row.name;
  if (row.widens) {
    EXPECT_GE(during.sigma_m, before.sigma_m) << row.name << ": narrowed without landmarks";
    EXPECT_GT(during.sigma_m, 1.5 * clean.sigma_m) << row.name << ": trusted stale data";
  }
  EXPECT_LT(after.error_m, 0.10) << row.name;
}

std::string row_name(const ::testing::TestParamInfo<Row>& row) { return test_name(row.param.name); }
INSTANTIATE_TEST_SUITE_P(BallBlaster, FaultMatrix, ::testing::ValuesIn(rows()), row_name);

// A kidnapping: the robot carried off while it drives back across the field (the world's
// kidnap_at_s). No device is at fault; the localization filter is, and its health shows it
// (the summary's timeline has the filter as `localization`). The board's single filter
// cannot recover: every goal corner it sees afterwards is gated. The multi-hypothesis
// filter (method multi_hypothesis) starts hypotheses from goal-pair fixes and recovers.
struct Kidnapped {
  boards::RunSummary summary;
  std::optional<boards::HealthEvent> shown;  // the filter's first change after the kidnapping
  std::optional<double> back_ok_s;           // its first return to ok after that, from the kidnapping
  std::optional<double> within_10cm_s;       // from the kidnapping until the estimate is within 10 cm for good
};

constexpr double kKidnapAt = kWhileDriving;

Kidnapped kidnapped(const std::string& method) {
  std::string text = sample_board_text("sim-ballblaster.toml");
  text.replace(text.find("[world]\n"), 8, "[world]\nkidnap_at_s = 26.5\nkidnap_to = [0.3, 0.5, 90.0]\n");
  const std::string fused = "method = \"fused\"";
  text.replace(text.find(fused), fused.size(), "method = \"" + method + "\"");
  Kidnapped k{match(text), {}, {}, {}};
  for (const auto& e : k.summary.health_events) {
    if (e.role != "localization" || e.t_s < kKidnapAt) continue;
    if (!k.shown) k.shown = e;
    if (k.shown && e.to == "ok" && !k.back_ok_s) k.back_ok_s = e.t_s - kKidnapAt;
  }
  const auto& track = k.summary.track;
  for (std::size_t i = track.t_s.size(); i-- > 0 && track.t_s[i] > kKidnapAt;) {
    const auto& e = track.methods.front().poses[i].pose;
    if (std::hypot(e.x_m - track.truth[i].x_m, e.y_m - track.truth[i].y_m) > 0.10) break;
    k.within_10cm_s = track.t_s[i] - kKidnapAt;
  }
  return k;
}

TEST(FaultMatrix, AKidnappingShowsInTheFiltersHealthAndTheMultiHypothesisFilterRecovers) {
  struct Case {
    const char* method;
    const char* message;    // the filter's health message
    double show_within_s;   // after the kidnapping
    bool recovers;
  };
  // The single filter sees it when ten landmarks in a row are gated: once the goal is in
  // view again. The multi-hypothesis filter's best hypothesis loses its support at once.
  for (const Case& c : {Case{"fused", "landmarks gated in a row", 6.0, false},
                        Case{"multi_hypothesis", "best hypothesis weakly supported", 1.0, true}}) {
    const auto k = kidnapped(c.method);
    const auto& s = k.summary;
    EXPECT_EQ(s.ticks, static_cast<std::uint64_t>(kRun / 0.005));
    EXPECT_EQ(s.overruns, 0u);
    ASSERT_TRUE(k.shown.has_value()) << c.method << ": the kidnapping showed in no health";
    EXPECT_EQ(k.shown->from, "ok");
    EXPECT_EQ(k.shown->to, "degraded");
    EXPECT_THAT(k.shown->message, HasSubstr(c.message));
    const std::string back = k.back_ok_s ? std::to_string(*k.back_ok_s) + " s after" : "never";
    const std::string near = k.within_10cm_s ? std::to_string(*k.within_10cm_s) + " s after" : "never";
    std::printf("%-17s kidnapping shown after %.3f s (%s: %s), back to ok %s, within 10 cm for good %s\n", c.method,
                k.shown->t_s - kKidnapAt, k.shown->to.c_str(), k.shown->message.c_str(), back.c_str(), near.c_str());
    EXPECT_LE(k.shown->t_s - kKidnapAt, c.show_within_s) << c.method;
    if (c.recovers) {
      ASSERT_TRUE(k.back_ok_s.has_value()) << c.method << " did not recover";
      ASSERT_TRUE(k.within_10cm_s.has_value()) << c.method;
      EXPECT_LE(*k.within_10cm_s, 6.0) << c.method;  // Run.AfterAKidnapping...: lost for at most 6 s
    } else {
      EXPECT_FALSE(k.back_ok_s.has_value()) << c.method << " says it recovered";
      EXPECT_FALSE(k.within_10cm_s.has_value()) << c.method << " recovered: the table says it cannot";
    }
  }
}

}  // namespace
