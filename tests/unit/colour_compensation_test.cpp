// Per-frame colour compensation (Ball Blaster eqs 1-3) against rendered frames whose
// brightness and colour balance the test changes: a table trained under even light fails
// on a cast frame as it is and works again through the compensated table; a frame whose
// reference spans too little of a channel is rejected.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "heap_counter.hpp"
#include "touchline/vision/colour_compensation.hpp"
#include "touchline/vision/colour_space.hpp"
#include "vision_frames.hpp"

namespace vision = touchline::vision;
namespace tt = touchline::testing;

namespace {

using touchline::testing::cls;

// The reference card: black and white patches at the bottom corners of the image, printed
// in the field's black (20) and white (235).
constexpr vision::ImageRect kBlack{0, 224, 40, 16};
constexpr vision::ImageRect kWhite{280, 224, 40, 16};

vision::CompensationConfig config() {
  vision::CompensationConfig c;
  c.black = kBlack;
  c.white = kWhite;
  c.black_level = 20.0;
  c.white_level = 235.0;
  c.min_range = 40.0;
  return c;
}

// A test frame with the reference painted in, then cast and encoded.
tt::TestFrame cast_frame(const tt::Shot& shot, std::array<double, 3> gain, std::array<double, 3> offset,
                         std::uint64_t seed) {
  auto f = tt::render_frame(tt::renderer(), shot, 0.0, seed);
  tt::paint(f, kBlack.u, kBlack.v, kBlack.width, kBlack.height, *touchline::field::named_color("black"));
  tt::paint(f, kWhite.u, kWhite.v, kWhite.width, kWhite.height, *touchline::field::named_color("white"));
  tt::colour_cast(f, gain, offset);
  // Sensor noise after the cast, as a camera adds it.
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 2.0);
  for (auto& b : f.rgb) b = static_cast<std::uint8_t>(std::clamp(std::lround(b + noise(rng)), 0L, 255L));
  f.encode();
  return f;
}

vision::YuyvView view_of(const tt::TestFrame& f) {
  return vision::YuyvView(f.yuyv.data(), f.width, f.height, static_cast<std::size_t>(f.width) * 2);
}

const tt::Shot kShot{{0.1, 0.1, tt::deg(10.0)}, 0.0, -0.3, {0.6, 0.0}};

// The base table is trained as a robot's would be: on frames under several lights, each
// compensated by its own reference, so it knows colours as compensation returns them (with
// their noise stretched where a channel was dim). The test's casts are other ones.
const vision::ColourTable& trained_table() {
  static const vision::ColourTable t = [] {
    const std::vector<std::pair<std::array<double, 3>, std::array<double, 3>>> lights = {
        {{1.0, 1.0, 1.0}, {0.0, 0.0, 0.0}}, {{0.7, 0.7, 0.55}, {10.0, 10.0, 15.0}}, {{0.9, 1.0, 0.8}, {25.0, 20.0, 25.0}}};
    std::vector<vision::LabelledPixel> pixels;
    std::uint64_t seed = 100;
    for (const auto& shot : tt::training_shots()) {
      for (const auto& [gain, offset] : lights) {
        const auto f = cast_frame(shot, gain, offset, seed++);
        const auto reading = vision::read_reference(view_of(f), config());
        for (auto p : tt::labelled({f})) {
          p.colour = vision::compensate(p.colour, reading, config());
          pixels.push_back(p);
        }
      }
    }
    return vision::ColourTable::train(pixels, {});
  }();
  return t;
}

}  // namespace

TEST(ColourCompensation, TheReferenceMapsBackToItsPrintedLevels) {
  const auto f = cast_frame(kShot, {0.6, 0.75, 0.5}, {15.0, 10.0, 20.0}, 3);
  const auto reading = vision::read_reference(view_of(f), config());
  ASSERT_EQ(reading.status, vision::CompensationStatus::accepted);
  // Black (20) became 0.6 * 20 + 15 = 27 in red, white (235) 0.5 * 235 + 20 = 137.5 in blue;
  // the means are read back through YUYV, so within a few levels.
  EXPECT_NEAR(reading.black[0], 27.0, 4.0);
  EXPECT_NEAR(reading.white[2], 137.5, 4.0);
  const auto black = vision::yuv_to_rgb(vision::compensate(vision::rgb_to_yuv({27, 25, 30}), reading, config()));
  EXPECT_NEAR(black.r, 20, 4);
  // A cast orange goes back to the field's orange (250, 120, 20) within a few levels.
  const vision::Rgb8 cast_orange{static_cast<std::uint8_t>(0.6 * 250 + 15), static_cast<std::uint8_t>(0.75 * 120 + 10),
                                 static_cast<std::uint8_t>(0.5 * 20 + 20)};
  const auto back = vision::yuv_to_rgb(vision::compensate(vision::rgb_to_yuv(cast_orange), reading, config()));
  EXPECT_NEAR(back.r, 250, 8);
  EXPECT_NEAR(back.g, 120, 8);
  EXPECT_NEAR(back.b, 20, 8);
}

TEST(ColourCompensation, ACastFrameIsClassifiedRightThroughTheCompensatedTable) {
  const auto& base = trained_table();
  for (const auto& [gain, offset] : std::vector<std::pair<std::array<double, 3>, std::array<double, 3>>>{
           {{0.6, 0.75, 0.5}, {15.0, 10.0, 20.0}},   // dim, blue-starved
           {{0.8, 0.8, 0.8}, {40.0, 40.0, 40.0}},    // washed out
           {{0.85, 1.0, 1.05}, {0.0, 5.0, 0.0}}}) {  // a white-balance shift
    const auto f = cast_frame(kShot, gain, offset, 5);
    vision::ClassImage img(f.width, f.height);
    base.classify(view_of(f), img);
    tt::Confusion raw;
    tt::count(f, img, raw);

    vision::CompensatedTable comp(base, config());
    ASSERT_TRUE(comp.update(view_of(f)));
    comp.table().classify(view_of(f), img);
    tt::Confusion fixed;
    tt::count(f, img, fixed);
    double worst_raw = 1.0;
    for (const char* name : {"orange", "green", "white", "yellow"}) {
      EXPECT_GT(fixed.recall(cls(name)), 0.9) << name << " gain " << gain[0];
      EXPECT_GT(fixed.precision(cls(name)), 0.9) << name << " gain " << gain[0];
      worst_raw = std::min(worst_raw, raw.recall(cls(name)));
    }
    // Without compensation the same table loses at least one class badly.
    EXPECT_LT(worst_raw, 0.5) << "gain " << gain[0];
  }
}

TEST(ColourCompensation, LowDynamicRangeRejectsTheFrameAndKeepsTheTable) {
  const auto& base = trained_table();
  vision::CompensatedTable comp(base, config());
  const auto good = cast_frame(kShot, {0.9, 0.9, 0.9}, {5.0, 5.0, 5.0}, 7);
  ASSERT_TRUE(comp.update(view_of(good)));
  const auto cells = comp.table().cells();
  // The report's dark blue channel: under 4 % of the range used.
  const auto dark = cast_frame(kShot, {0.9, 0.9, 0.04}, {5.0, 5.0, 5.0}, 8);
  EXPECT_FALSE(comp.update(view_of(dark)));
  EXPECT_EQ(comp.last_reading().status, vision::CompensationStatus::low_range);
  EXPECT_EQ(comp.last_reading().low_channel, 2);
  EXPECT_LT(comp.last_reading().range(), 40.0);
  EXPECT_EQ(comp.table().cells(), cells);

  vision::CompensationConfig outside = config();
  outside.white = {300, 230, 40, 16};
  EXPECT_EQ(vision::read_reference(view_of(good), outside).status, vision::CompensationStatus::bad_region);
}

TEST(ColourCompensation, TheTableIsRebuiltOnlyWhenTheReferenceMovesAndWithoutAllocating) {
  const auto& base = trained_table();
  vision::CompensatedTable comp(base, config());
  const auto a = cast_frame(kShot, {0.8, 0.8, 0.8}, {10.0, 10.0, 10.0}, 9);
  const auto b = cast_frame(kShot, {0.8, 0.8, 0.8}, {10.0, 10.0, 10.0}, 10);  // other noise only
  const auto c = cast_frame(kShot, {0.6, 0.6, 0.6}, {10.0, 10.0, 10.0}, 11);
  const auto before = tt::heap_allocations();
  EXPECT_TRUE(comp.update(view_of(a)));
  EXPECT_TRUE(comp.update(view_of(b)));
  EXPECT_EQ(comp.rebuilds(), 1U);
  EXPECT_TRUE(comp.update(view_of(c)));
  EXPECT_EQ(comp.rebuilds(), 2U);
  EXPECT_EQ(tt::heap_allocations(), before);
}

// The rebuild skips cells far from every class; the table is the one the plain rule (the
// majority of eight colours per cell, unknown only when all are) gives, cell for cell.
TEST(ColourCompensation, TheRebuiltTableIsTheMajorityOfEightColoursPerCell) {
  const auto& base = trained_table();
  for (const auto& [gain, offset] : std::vector<std::pair<std::array<double, 3>, std::array<double, 3>>>{
           {{0.6, 0.75, 0.5}, {15.0, 10.0, 20.0}}, {{1.0, 1.0, 1.0}, {0.0, 0.0, 0.0}}, {{0.3, 0.35, 0.3}, {5.0, 5.0, 5.0}}}) {
    const auto f = cast_frame(kShot, gain, offset, 21);
    vision::CompensatedTable comp(base, config());
    ASSERT_TRUE(comp.update(view_of(f)));
    const auto& reading = comp.last_reading();
    std::size_t differ = 0, named = 0;
    for (std::size_t i = 0; i < vision::kTableCells; ++i) {
      const auto c = vision::table_cell_centre(i);
      std::array<int, vision::kMaxClasses> votes{};
      for (int k = 0; k < 8; ++k) {
        const vision::Yuv p{static_cast<std::uint8_t>(c.y + ((k & 1) ? 2 : -2)),
                            static_cast<std::uint8_t>(c.u + ((k & 2) ? 2 : -2)),
                            static_cast<std::uint8_t>(c.v + ((k & 4) ? 2 : -2))};
        ++votes[base.classify(vision::compensate(p, reading, config()))];
      }
      votes[vision::kUnknown] = 0;
      const auto best = std::max_element(votes.begin(), votes.end());
      const auto expected = *best == 0 ? vision::kUnknown : static_cast<vision::ColourClass>(best - votes.begin());
      differ += comp.table().cell(i) != expected;
      named += expected != vision::kUnknown;
    }
    EXPECT_EQ(differ, 0U) << "gain " << gain[0];
    EXPECT_GT(named, 50U);
  }
}
