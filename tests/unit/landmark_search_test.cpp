// The head's landmark search: still looks stepped across the pan range, a look counted only
// with a frame exposed after the head stopped, and a landmark cut by the frame re-centred.

#include "touchline/behaviour/landmark_search.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace behaviour = touchline::behaviour;
namespace hal = touchline::hal;

namespace {
hal::Timestamp at(double s) { return hal::Timestamp::from_seconds(s); }

behaviour::LandmarkSearchConfig config() {
  behaviour::LandmarkSearchConfig c;
  c.pan_min_rad = -1.0;
  c.pan_max_rad = 1.0;
  c.step_rad = 0.6;
  c.hold_s = 0.1;
  return c;
}

// A head that reaches its goal in one cycle; a frame every 50 ms, exposed at its time.
struct Head {
  double pan = 0.0;
  bool moving = false;
  void follow(const behaviour::HeadRequest& r) {
    moving = std::abs(r.pan_rad - pan) > 1e-9;
    pan = r.pan_rad;
  }
};
}  // namespace

TEST(LandmarkSearch, StepsAcrossThePanRangeHoldingStillForAFrameAtEachLook) {
  behaviour::LandmarkSearch search(config());
  Head head;
  std::vector<double> looks;
  behaviour::LandmarkView view;
  for (int i = 0; i < 400; ++i) {
    const double t = i * 0.02;
    if (i % 5 == 0) view = {static_cast<std::uint64_t>(i / 5 + 1), at(t), 0, {}, {}};
    const auto r = search.step(at(t), head.pan, head.moving, view);
    if (looks.empty() || looks.back() != r.pan_rad) looks.push_back(r.pan_rad);
    head.follow(r);
  }
  // 0, 0.6, then back at the end of the range: 0, -0.6, 0, 0.6, ...
  ASSERT_GE(looks.size(), 6u);
  EXPECT_DOUBLE_EQ(looks[0], 0.0);
  EXPECT_DOUBLE_EQ(looks[1], 0.6);
  EXPECT_DOUBLE_EQ(looks[2], 0.0);
  EXPECT_DOUBLE_EQ(looks[3], -0.6);
  EXPECT_DOUBLE_EQ(looks[4], 0.0);
  for (double p : looks) EXPECT_LE(std::abs(p), 1.0);
  // 8 s: each look holds at least hold_s and waits for a frame after the stop (every 50 ms).
  EXPECT_GT(search.counters().looks, 40u);
  EXPECT_LT(search.counters().looks, 8.0 / 0.1);
}

TEST(LandmarkSearch, AFrameExposedBeforeTheHeadStoppedDoesNotCount) {
  behaviour::LandmarkSearch search(config());
  // The head is there from t = 0, but the only frame was exposed before (t = -0.1).
  const behaviour::LandmarkView old{1, at(-0.1), 0, {}, {}};
  for (int i = 0; i < 50; ++i) {
    const auto r = search.step(at(i * 0.02), 0.0, false, old);
    EXPECT_DOUBLE_EQ(r.pan_rad, 0.0) << "moved on without a still frame at " << i;
  }
  EXPECT_EQ(search.counters().looks, 0u);
}

TEST(LandmarkSearch, ALandmarkCutByTheFrameIsCentredForAnotherLook) {
  behaviour::LandmarkSearch search(config());
  behaviour::LandmarkView cut{1, at(0.0), 1, {}, {}};
  cut.bearing_rad[0] = 0.45;  // seen at the frame's left edge, not whole
  cut.complete[0] = false;
  auto r = search.step(at(0.0), 0.0, false, cut);
  r = search.step(at(0.12), 0.0, false, cut);
  EXPECT_DOUBLE_EQ(r.pan_rad, 0.45);
  EXPECT_EQ(search.counters().recentred, 1u);
  // Centred, it is whole: the search steps on from there.
  behaviour::LandmarkView whole{2, at(0.2), 1, {}, {}};
  whole.bearing_rad[0] = 0.45;
  whole.complete[0] = true;
  r = search.step(at(0.2), 0.45, false, whole);
  r = search.step(at(0.32), 0.45, false, whole);
  EXPECT_DOUBLE_EQ(r.pan_rad, 0.45 - 0.6);  // 0.45 + 0.6 is past the end: back the other way
  EXPECT_EQ(search.counters().whole_seen, 1u);
  EXPECT_EQ(search.counters().recentred, 1u);
}

TEST(LandmarkSearch, RefusesAnEmptyRange) {
  auto c = config();
  c.pan_max_rad = c.pan_min_rad;
  EXPECT_THROW(behaviour::LandmarkSearch{c}, std::invalid_argument);
}
