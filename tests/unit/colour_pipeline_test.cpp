// The colour pipeline after the table: adaptive sampling, the 3x3 same-class filter
// (eqs 17-18), horizon rejection, and the ball, measured against the renderer's truth at
// several distances and bearings.

#include <gtest/gtest.h>

#include <cmath>

#include "heap_counter.hpp"
#include "touchline/vision/adaptive_sampling.hpp"
#include "touchline/vision/ball_detector.hpp"
#include "touchline/vision/class_filter.hpp"
#include "touchline/vision/goal_corners.hpp"
#include "vision_frames.hpp"

namespace vision = touchline::vision;
namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
namespace tt = touchline::testing;

namespace {

using touchline::testing::cls;

const vision::ColourTable& table() { return tt::trained_table(); }

vision::YuyvView view_of(const tt::TestFrame& f) {
  return vision::YuyvView(f.yuyv.data(), f.width, f.height, static_cast<std::size_t>(f.width) * 2);
}

vision::ClassMask ball_and_goals() {
  vision::ClassMask m{};
  m[cls("orange")] = m[cls("blue")] = m[cls("yellow")] = true;
  return m;
}

constexpr double kHeight = 0.12;

// The robot at (-0.6, 0) facing the yellow goal, the ball `d` away at bearing `b`.
tt::Shot ball_shot(double d, double b_deg, double pan_deg = 0.0) {
  tt::Shot s;
  s.robot = {-0.6, 0.0, 0.0};
  s.pan = tt::deg(pan_deg);
  s.tilt = -0.2;
  s.ball = {-0.6 + d * std::cos(tt::deg(b_deg)), d * std::sin(tt::deg(b_deg))};
  return s;
}

}  // namespace

TEST(AdaptiveSampling, FindsTheWholeBallWhileClassifyingAFractionOfTheFrame) {
  for (double d : {0.3, 0.6, 1.0}) {
    auto f = tt::render_frame(tt::renderer(), ball_shot(d, 5.0), 2.0, 3);
    f.encode();
    vision::ClassImage full(f.width, f.height), sampled(f.width, f.height);
    table().classify(view_of(f), full);
    vision::SamplingConfig config;
    config.step = 4;
    config.interesting[cls("orange")] = true;
    vision::AdaptiveSampler sampler(f.width, f.height, config);
    const auto before = tt::heap_allocations();
    const std::size_t n = sampler.run(table(), view_of(f), sampled);
    EXPECT_EQ(tt::heap_allocations(), before);
    int ball = 0, missed = 0;
    for (int v = 0; v < f.height; ++v)
      for (int u = 0; u < f.width; ++u) {
        if (full.at(u, v) != cls("orange")) continue;
        ++ball;
        missed += sampled.at(u, v) != cls("orange");
      }
    EXPECT_GT(ball, 20) << d;
    EXPECT_EQ(missed, 0) << d;
    EXPECT_LT(n, static_cast<std::size_t>(f.width * f.height) / 5) << d;
    // Only the grid and the blocks around the ball: the rest is unknown.
    EXPECT_GT(n, static_cast<std::size_t>(sampler.blocks_across() * sampler.blocks_down()));
  }
  // Nothing of interest in view: the grid only.
  tt::Shot empty = ball_shot(0.5, 0.0);
  empty.ball_visible = false;
  auto f = tt::render_frame(tt::renderer(), empty, 2.0, 4);
  f.encode();
  vision::SamplingConfig config;
  config.interesting[cls("orange")] = true;
  vision::AdaptiveSampler sampler(f.width, f.height, config);
  vision::ClassImage img(f.width, f.height);
  EXPECT_EQ(sampler.run(table(), view_of(f), img), 80U * 60U);
  EXPECT_THROW(vision::AdaptiveSampler(320, 240, {0, {}}), std::invalid_argument);
}

TEST(SameClassFilter, KeepsAPixelWithEnoughOfItsClassAround) {
  vision::ClassImage in(8, 6), out(8, 6);
  const auto orange = cls("orange"), green = cls("green");
  for (int v = 1; v <= 3; ++v)
    for (int u = 1; u <= 3; ++u) in.set(u, v, orange);  // a 3x3 ball blob
  in.set(6, 4, orange);                                   // a lone speck
  in.set(6, 1, green);                                    // a lone speck of a class not filtered
  vision::ClassMask m{};
  m[orange] = true;
  // A corner of the blob has itself and 3 more: 4 of 9.
  EXPECT_EQ(vision::filter_same_class(in, out, m, 4), 1U);
  EXPECT_EQ(out.at(1, 1), orange);
  EXPECT_EQ(out.at(2, 2), orange);
  EXPECT_EQ(out.at(6, 4), vision::kUnknown);
  EXPECT_EQ(out.at(6, 1), green);
  // With t = 5 the corners go, judged on the input: the edges' middles (6 of 9) stay.
  EXPECT_EQ(vision::filter_same_class(in, out, m, 5), 5U);
  EXPECT_EQ(out.at(1, 1), vision::kUnknown);
  EXPECT_EQ(out.at(2, 1), orange);
  EXPECT_EQ(out.at(2, 2), orange);
}

TEST(SameClassFilter, RemovesSpecklesFromARenderedFrameAndKeepsTheBall) {
  auto f = tt::render_frame(tt::renderer(), ball_shot(0.5, 0.0), 2.0, 5);
  // Speckles the colour of the ball on the carpet: the Bayer mask's odd colours.
  for (int i = 0; i < 26 * 13; ++i) {
    const int u = 4 + 12 * (i % 26), v = 130 + 8 * (i / 26);  // apart, so no two touch
    if (f.truth_at(u, v) != cls("green") || !f.interior(u, v) || !f.interior(u + 1, v)) continue;
    tt::paint(f, u, v, 2, 1, {250, 120, 20});  // a YUYV pair: both share the chroma
    f.truth[static_cast<std::size_t>(v) * f.width + u] = cls("green");
    f.truth[static_cast<std::size_t>(v) * f.width + u + 1] = cls("green");
  }
  f.encode();
  vision::ClassImage raw(f.width, f.height), clean(f.width, f.height);
  table().classify(view_of(f), raw);
  vision::ClassMask m{};
  m[cls("orange")] = true;
  const auto before = tt::heap_allocations();
  vision::filter_same_class(raw, clean, m, 4);
  EXPECT_EQ(tt::heap_allocations(), before);
  vision::BallDetector detector(f.width, f.height, {cls("orange"), 1, 0.021, kHeight});
  const auto noisy = detector.detect(raw, tt::renderer().intrinsics(), 0.0, -0.2);
  const auto filtered = detector.detect(clean, tt::renderer().intrinsics(), 0.0, -0.2);
  EXPECT_GT(noisy.blobs, 20);
  EXPECT_EQ(filtered.blobs, 1);
  EXPECT_GT(filtered.pixels, noisy.pixels * 8 / 10);
}

TEST(Horizon, MatchesWhereFarLevelPointsAppearAndRejectsTheBallAboveIt) {
  const auto r = tt::renderer();
  for (double tilt : {-0.3, -0.1, 0.0, 0.15}) {
    const auto pose = mocks::camera_pose({0.0, 0.0, 0.0}, {0.0, kHeight}, 0.0, tilt);
    const auto px = hal::project(r.intrinsics(), mocks::to_camera_frame(pose, {500.0, 0.0, kHeight}));
    ASSERT_TRUE(px);
    EXPECT_NEAR(vision::horizon_row(r.intrinsics(), tilt), (*px)[1], 0.05) << tilt;
  }
  vision::ClassImage img(4, 10);
  for (int v = 0; v < 10; ++v) img.set(1, v, cls("orange"));
  img.set(2, 0, cls("blue"));
  EXPECT_EQ(vision::reject_above_horizon(img, cls("orange"), 3.5), 4U);  // rows 0..3
  EXPECT_EQ(img.at(1, 3), vision::kUnknown);
  EXPECT_EQ(img.at(1, 4), cls("orange"));
  EXPECT_EQ(img.at(2, 0), cls("blue"));
}

// The whole colour pipeline on rendered frames: the ball is found at each distance and
// bearing, its centre within 1.5 pixels of where the camera model puts the ball's centre,
// its bearing within 1 degree and its distance within 5 %.
TEST(BallDetector, FindsTheBallAtSeveralDistancesAndBearings) {
  (void)table();  // trained once, before the allocation counts
  const auto r = tt::renderer();
  const auto& k = r.intrinsics();
  vision::SamplingConfig config;
  config.interesting = ball_and_goals();
  vision::AdaptiveSampler sampler(k.width, k.height, config);
  vision::BallDetector detector(k.width, k.height, {cls("orange"), 12, 0.021, kHeight});
  vision::ClassImage sampled(k.width, k.height), clean(k.width, k.height);
  vision::ClassMask ball_only{};
  ball_only[cls("orange")] = true;
  int shots = 0, found = 0;
  double worst_px = 0.0, worst_bearing = 0.0, worst_distance = 0.0;
  std::uint64_t seed = 20;
  for (double d : {0.3, 0.5, 0.8, 1.1})
    for (double b : {-20.0, 0.0, 15.0})
      for (double pan : {0.0, -8.0}) {
        const auto shot = ball_shot(d, b, pan);
        auto f = tt::render_frame(r, shot, 2.0, seed++, kHeight);
        f.encode();
        const auto pose = mocks::camera_pose(shot.robot, {0.0, kHeight}, shot.pan, shot.tilt);
        const auto truth = hal::project(k, mocks::to_camera_frame(pose, {shot.ball[0], shot.ball[1], 0.021}));
        ASSERT_TRUE(truth);
        ++shots;
        const auto before = tt::heap_allocations();
        sampler.run(table(), view_of(f), sampled);
        const auto where = sampler.whole_blocks();
        vision::filter_same_class(sampled, clean, config.interesting, 4, where);
        vision::reject_above_horizon(clean, cls("orange"), vision::horizon_row(k, shot.tilt), where);
        const auto ball = detector.detect(clean, k, shot.pan, shot.tilt, where);
        EXPECT_EQ(tt::heap_allocations(), before);
        // Visiting only the sampled blocks gives what visiting the whole image gives.
        vision::ClassImage everywhere(k.width, k.height);
        vision::filter_same_class(sampled, everywhere, config.interesting, 4);
        vision::reject_above_horizon(everywhere, cls("orange"), vision::horizon_row(k, shot.tilt));
        for (int v = 0; v < k.height; v += 3)
          for (int u = 0; u < k.width; ++u) ASSERT_EQ(everywhere.at(u, v), clean.at(u, v)) << u << " " << v;
        const auto ball_everywhere = detector.detect(everywhere, k, shot.pan, shot.tilt);
        EXPECT_EQ(ball_everywhere.pixels, ball.pixels);
        EXPECT_EQ(ball_everywhere.u, ball.u);
        if (!ball.found) {
          ADD_FAILURE() << "no ball at d " << d << " b " << b << " pan " << pan;
          continue;
        }
        ++found;
        EXPECT_FALSE(ball.touches_edge) << d << " " << b << " " << pan;
        const double err = std::hypot(ball.u - (*truth)[0], ball.v - (*truth)[1]);
        worst_px = std::max(worst_px, err);
        EXPECT_LT(err, 1.5) << d << " " << b << " " << pan;
        EXPECT_TRUE(ball.on_floor);
        worst_bearing = std::max(worst_bearing, std::abs(ball.bearing_rad - tt::deg(b)));
        worst_distance = std::max(worst_distance, std::abs(ball.distance_m - d) / d);
        EXPECT_NEAR(ball.bearing_rad, tt::deg(b), tt::deg(1.0)) << d << " " << b << " " << pan;
        EXPECT_NEAR(ball.distance_m, d, 0.05 * d) << d << " " << b << " " << pan;
        EXPECT_NEAR(ball.distance_from_size_m, d, 0.15 * d) << d << " " << b << " " << pan;
      }
  EXPECT_EQ(found, shots);
  std::printf("ball: %d of %d found; worst centre error %.2f px, bearing %.2f deg, distance %.1f %%\n", found, shots,
              worst_px, worst_bearing * 180.0 / 3.14159265358979, 100.0 * worst_distance);
  // No ball in view: none found.
  tt::Shot empty = ball_shot(0.5, 0.0);
  empty.ball_visible = false;
  auto f = tt::render_frame(r, empty, 2.0, 99, kHeight);
  f.encode();
  sampler.run(table(), view_of(f), sampled);
  vision::filter_same_class(sampled, clean, config.interesting, 4);
  EXPECT_FALSE(detector.detect(clean, k, 0.0, -0.2).found);
}

// The report's other two rules (4.4.2) on a hand-made column layout, and on a rendered
// frame of a goal, whose goal and carpet they leave alone.
TEST(FloorRules, NoGrassAboveAGoalAndNoGoalBelowTheGrassLine) {
  const auto green = cls("green"), blue = cls("blue"), white = cls("white");
  vision::ClassImage img(3, 20);
  for (int v = 0; v < 20; ++v) img.set(0, v, v < 4 ? white : v < 6 ? green : v < 10 ? blue : green);
  img.set(0, 15, blue);   // a highlight taken for the goal, on the carpet
  img.set(1, 2, green);   // a green speck high up, alone: no grass line there
  for (int v = 8; v < 20; ++v) img.set(1, v, green);
  img.set(1, 12, blue);   // below column 1's grass line (row 8)
  img.set(2, 1, blue);    // column 2: goal pixels and nothing else
  img.set(2, 2, blue);
  vision::ClassMask goals{};
  goals[blue] = true;
  vision::FloorRules rules(3, green, goals);
  const auto before = tt::heap_allocations();
  const auto removed = rules.apply(img);
  EXPECT_EQ(tt::heap_allocations(), before);
  EXPECT_EQ(removed.grass, 2U);  // column 0, rows 4 and 5
  EXPECT_EQ(img.at(0, 4), vision::kUnknown);
  EXPECT_EQ(img.at(0, 3), white);
  EXPECT_EQ(img.at(0, 7), blue);
  EXPECT_EQ(img.at(0, 12), green);
  EXPECT_EQ(removed.goal, 2U);   // (0, 15) and (1, 12)
  EXPECT_EQ(img.at(0, 15), vision::kUnknown);
  EXPECT_EQ(img.at(1, 12), vision::kUnknown);
  EXPECT_EQ(img.at(1, 2), green);
  EXPECT_EQ(img.at(2, 1), blue);

  // A rendered goal: a green line along its top edge goes, the goal itself stays.
  tt::Shot shot;
  shot.robot = {0.0, 0.0, tt::deg(180.0)};
  shot.tilt = -0.1;
  shot.ball_visible = false;
  auto f = tt::render_frame(tt::renderer(), shot, 2.0, 5);
  int top = -1;
  for (int v = 0; v < f.height && top < 0; ++v)
    if (f.truth_at(160, v) == blue) top = v;
  ASSERT_GT(top, 2);
  for (int u = 150; u < 170; ++u) tt::paint(f, u, top - 1, 1, 1, *touchline::field::named_color("green"));
  f.encode();
  vision::ClassImage full(f.width, f.height);
  table().classify(view_of(f), full);
  std::size_t goal_before = 0, goal_after = 0;
  for (int v = 0; v < f.height; ++v)
    for (int u = 0; u < f.width; ++u) goal_before += full.at(u, v) == blue;
  vision::FloorRules frame_rules(f.width, green, goals);
  const auto r = frame_rules.apply(full);
  for (int v = 0; v < f.height; ++v)
    for (int u = 0; u < f.width; ++u) goal_after += full.at(u, v) == blue;
  EXPECT_GE(r.grass, 18U);
  for (int u = 152; u < 168; ++u) EXPECT_NE(full.at(u, top - 1), green) << u;
  EXPECT_GT(goal_before, 1000U);
  EXPECT_GE(goal_after, goal_before * 99 / 100);
}

// The sampled versions of the floor rules and of the goal corners visit only the columns
// and rows that can hold an answer; they must give the full versions' answer exactly.
TEST(FloorRules, OnASampledImageTheBlocksVersionGivesTheFullAnswer) {
  const auto green = cls("green"), white = cls("white");
  int frames = 0;
  std::size_t changed = 0;
  std::uint64_t seed = 70;
  for (const double heading : {0.0, 180.0, 150.0, -20.0})
    for (const double tilt : {-0.1, -0.25}) {
      tt::Shot shot;
      shot.robot = {heading > 90.0 ? 0.2 : -0.2, 0.1, tt::deg(heading)};
      shot.tilt = tilt;
      shot.ball = {shot.robot.x_m + 0.4 * std::cos(tt::deg(heading)), 0.1};
      auto f = tt::render_frame(tt::renderer(), shot, 2.0, seed++);
      // A blue patch on the carpet (a highlight taken for a goal), for rule 3 to remove.
      if (f.truth_at(43, f.height - 17) == green) tt::paint(f, 40, f.height - 20, 6, 6, *touchline::field::named_color("blue"));
      f.encode();
      vision::SamplingConfig sc;
      sc.interesting = ball_and_goals();
      vision::AdaptiveSampler sampler(f.width, f.height, sc);
      vision::ClassImage sampled(f.width, f.height), a(f.width, f.height), b(f.width, f.height);
      sampler.run(table(), view_of(f), sampled);
      const auto where = sampler.whole_blocks();
      vision::filter_same_class(sampled, a, sc.interesting, 4, where);
      std::copy(a.row(0), a.row(0) + f.width * f.height, b.row(0));
      vision::ClassMask goals{};
      goals[cls("blue")] = goals[cls("yellow")] = true;
      vision::FloorRules full(f.width, green, goals), blocks(f.width, green, goals);
      const auto ra = full.apply(a);
      const auto before = tt::heap_allocations();
      const auto rb = blocks.apply(b, where);
      EXPECT_EQ(tt::heap_allocations(), before);
      EXPECT_EQ(ra.grass, rb.grass) << heading << " " << tilt;
      EXPECT_EQ(ra.goal, rb.goal) << heading << " " << tilt;
      EXPECT_TRUE(std::equal(a.row(0), a.row(0) + f.width * f.height, b.row(0))) << heading << " " << tilt;
      changed += ra.grass + ra.goal;
      for (const char* goal : {"blue", "yellow"}) {
        const vision::GoalCornerConfig gc{cls(goal), white, green, 60, 2};
        const double horizon = vision::horizon_row(tt::renderer().intrinsics(), tilt);
        const auto ga = vision::find_goal_corners(a, table(), view_of(f), gc, horizon);
        const auto gb = vision::find_goal_corners(a, table(), view_of(f), gc, horizon, where);
        EXPECT_EQ(ga.goal_pixels, gb.goal_pixels);
        EXPECT_EQ(ga.mid_u, gb.mid_u);
        EXPECT_EQ(ga.left.found, gb.left.found);
        EXPECT_EQ(ga.left.u, gb.left.u);
        EXPECT_EQ(ga.right.v, gb.right.v);
      }
      ++frames;
    }
  EXPECT_EQ(frames, 8);
  EXPECT_GT(changed, 0U) << "the frames should give the rules something to do";
}
