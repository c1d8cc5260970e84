// Untrusted landmarks (issue #12, docs/reliability.md#untrusted-landmarks): a coded landmark
// is input from the outside world, and another team can hold up a QR code. In the one
// scenario that reads coded landmarks (boards/sim-sanbot.toml, paper 003), a code is held
// in front of the robot's first stop, between it and the landmark that stop reads (L1),
// where the robot reads it instead: [world] foreign_code, which only the cameras see. Each
// row holds up another kind of code; for each, the code was read, it was refused where the
// row says and counted there, and the acted-on estimate never left the truth.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <ostream>
#include <string>
#include <vector>

#include "board_run.hpp"
#include "touchline/vision/landmark_payload.hpp"

namespace boards = touchline::boards;
namespace vision = touchline::vision;
using touchline::testing::run_board_text;
using touchline::testing::sample_board_text;
using touchline::testing::test_name;

namespace {

constexpr double kRun = 12.0;  // stop 1 (3 s), and on to stop 2, which reads L2

// L1 as the field file has it (boards/fields/sanbot-home.toml), and where the robot's
// first stop sees it: 1.03 m away, 4.6 degrees left of its heading.
constexpr double kL1x = -0.200, kL1y = -1.585;
constexpr const char* kL1Payload = "TL1;id=1;x=-0.200;y=-1.585;th=0;s=0.165*C6";
// The held code: 0.6 m from stop 1 on its line of sight to L1, facing the robot.
constexpr double kHeldX = 0.2075, kHeldY = -1.7362, kHeldFacingDeg = -20.4;

std::string payload(int id, double x, double y, double facing_deg, double size_m) {
  return vision::format_payload({id, x, y, facing_deg * std::numbers::pi / 180.0, size_m});
}

// Where a code is refused.
enum class Refused { by_reader, by_map, by_gate };

struct Row {
  const char* name;
  std::string code;         // the text the held code encodes
  Refused where;
  const char* reader_reason;  // by_reader: the vision::PayloadError name it is counted under
};
void PrintTo(const Row& row, std::ostream* os) { *os << row.name; }

std::vector<Row> rows() {
  std::string bad_crc = kL1Payload;
  bad_crc.replace(bad_crc.size() - 2, 2, "00");
  // One row for each place a code is refused, and for each kind of implausible payload;
  // every other reason of each check has its unit test (qr_landmark_test.cpp,
  // localization_sanbot_test.cpp): each row here costs a 12 s route.
  return {
      {"a corrupt checksum", bad_crc, Refused::by_reader, "bad_checksum"},
      {"a landmark off the field", payload(1, 9.0, kL1y, 0.0, 0.165), Refused::by_reader, "implausible"},
      {"a size too large to be ours", payload(1, kL1x, kL1y, 0.0, 0.9), Refused::by_reader, "implausible"},
      {"L1 at another size", payload(1, kL1x, kL1y, 0.0, 0.30), Refused::by_map, ""},
      {"L1 where it is held", payload(1, kHeldX, kHeldY, kHeldFacingDeg, 0.165), Refused::by_map, ""},
      // A copy of L1's own code: every check of the code passes, and the fix is wrong by
      // where it is held. The filter's gate must refuse it.
      {"a copy of L1's code", kL1Payload, Refused::by_gate, ""},
  };
}

std::string board_text() { return sample_board_text("sim-sanbot.toml"); }

std::string holding(const std::string& code) {
  std::string text = board_text();
  const std::string world = "[world]\n";
  const auto at = text.find(world);
  if (at == std::string::npos) throw std::logic_error("sim-sanbot.toml has no [world]");
  char keys[400];
  std::snprintf(keys, sizeof keys, "foreign_code = \"%s\"\nforeign_code_at = [%.4f, %.4f, %.1f]\n", code.c_str(), kHeldX,
                kHeldY, kHeldFacingDeg);
  return text.insert(at + world.size(), keys);
}

boards::RunSummary match(const std::string& text) { return run_board_text(text, kRun, 1); }

const boards::RunSummary& clean_match() {
  static const boards::RunSummary clean = match(board_text());
  return clean;
}

// The acted-on estimate's largest position error over the run.
double worst_error_m(const boards::RunTrack& track) {
  double worst = 0.0;
  for (std::size_t i = 0; i < track.t_s.size(); ++i) {
    const auto& e = track.methods.front().poses[i].pose;
    worst = std::max(worst, std::hypot(e.x_m - track.truth[i].x_m, e.y_m - track.truth[i].y_m));
  }
  return worst;
}

const boards::MethodScore* method(const boards::RunSummary& s, const std::string& name) {
  for (const auto& m : s.localization.methods) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

std::uint64_t fixes_refused(const boards::RunSummary& s) {
  return s.localization.fused.fixes_offered - s.localization.fused.fixes_accepted;
}

TEST(UntrustedCodes, TheCleanMatchReadsOnlyTheFieldsCodes) {
  const auto& s = clean_match();
  ASSERT_TRUE(s.front_codes.enabled);
  EXPECT_GT(s.front_codes.decoded, 5u);
  EXPECT_EQ(s.front_codes.accepted, s.front_codes.decoded);
  EXPECT_TRUE(s.front_codes.rejected.empty());
  EXPECT_EQ(s.front_codes.not_on_map, 0u);
  EXPECT_EQ(fixes_refused(s), 0u);
  EXPECT_LT(worst_error_m(s.track), 0.12);  // measured 0.095 m
}

class UntrustedCode : public ::testing::TestWithParam<Row> {};

TEST_P(UntrustedCode, IsRefusedCountedAndCannotMoveTheEstimate) {
  const Row& row = GetParam();
  const auto s = match(holding(row.code));
  const auto& clean = clean_match();
  const auto& codes = s.front_codes;
  ASSERT_TRUE(codes.enabled);
  const auto* sanbot = method(s, "sanbot");
  ASSERT_NE(sanbot, nullptr);
  const double worst = worst_error_m(s.track);
  std::uint64_t rejected = 0;
  for (const auto& [reason, n] : codes.rejected) rejected += n;
  std::printf("%-28s %llu decoded, %llu refused by the reader, %llu by the map; fixes: %llu offered, %llu refused "
              "(clean %llu); sanbot's worst fix %.3f m; the estimate's worst error %.3f m (clean %.3f m)\n",
              row.name, static_cast<unsigned long long>(codes.decoded), static_cast<unsigned long long>(rejected),
              static_cast<unsigned long long>(codes.not_on_map),
              static_cast<unsigned long long>(s.localization.fused.fixes_offered),
              static_cast<unsigned long long>(fixes_refused(s)), static_cast<unsigned long long>(fixes_refused(clean)),
              sanbot->position_error_max_m, worst, worst_error_m(clean.track));
  // The held code was read, and refused where the row says, and counted there.
  switch (row.where) {
    case Refused::by_reader: {
      const auto it = codes.rejected.find(row.reader_reason);
      ASSERT_NE(it, codes.rejected.end()) << row.name << ": not refused as " << row.reader_reason;
      EXPECT_GT(it->second, 0u);
      EXPECT_EQ(rejected, it->second) << row.name << ": refused for another reason too";
      EXPECT_EQ(codes.not_on_map, 0u);
      break;
    }
    case Refused::by_map:
      EXPECT_TRUE(codes.rejected.empty());
      EXPECT_GT(codes.not_on_map, 0u) << row.name << ": the map took it";
      break;
    case Refused::by_gate:
      EXPECT_TRUE(codes.rejected.empty());
      EXPECT_EQ(codes.not_on_map, 0u);
      // The paper's method, which trusts a code that is the field's, made fixes from it that
      // are wrong by where it is held; the filter refused them.
      EXPECT_GT(sanbot->position_error_max_m, 0.3) << row.name << ": the attack did not happen";
      EXPECT_GT(fixes_refused(s), fixes_refused(clean)) << row.name << ": the filter took the wrong fixes";
      EXPECT_GT(s.localization.fused.gated, clean.localization.fused.gated);
      break;
  }
  if (row.where != Refused::by_gate) {
    // Refused before it became a fix: the method made none from it.
    EXPECT_LT(sanbot->position_error_max_m, 0.1) << row.name;
  }
  // It cannot teleport the estimate. What it can do, being in view, is pull it through the
  // omnidirectional camera's candidates, which are bearings without an identity: a held code
  // is a candidate the filter takes for L1 (docs/reliability.md#untrusted-landmarks:
  // measured 0.15 to 0.17 m at worst, against 0.095 m without it).
  EXPECT_LT(worst, 0.20) << row.name;
  EXPECT_EQ(s.overruns, 0u);
}

std::string row_name(const ::testing::TestParamInfo<Row>& row) { return test_name(row.param.name); }
INSTANTIATE_TEST_SUITE_P(Sanbot, UntrustedCode, ::testing::ValuesIn(rows()), row_name);

}  // namespace
