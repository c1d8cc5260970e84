// The percept oracle's observations: where the truth is, with the configured noise,
// recognition rate, false positives, field of view and range.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim_fixtures.hpp"
#include "touchline/mocks/percept_oracle.hpp"

namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
namespace field = touchline::field;

namespace {
mocks::SimWorldConfig world_config() { return touchline::testing::quiet_world(10.0, 10.0); }

// Poles at 2 m straight ahead, at 45 degrees to the left, behind, and far away.
field::Field poles() {
  field::Field f;
  f.length_m = 10.0;
  f.width_m = 10.0;
  for (field::Point2 p : {field::Point2{2.0, 0.0}, field::Point2{1.0, 1.0}, field::Point2{-2.0, 0.0}, field::Point2{4.9, 0.0}}) {
    field::Pole pole;
    pole.position = p;
    pole.segments = {field::Rgb{}};
    f.poles.push_back(pole);
  }
  return f;
}
}  // namespace

TEST(PerceptOracle, SeesWhatIsInViewAndInRange) {
  mocks::SimWorld world(world_config());
  mocks::PerceptOracleConfig c;
  c.fov_rad = std::numbers::pi / 2.0;  // +-45 degrees
  c.max_range_m = 4.0;
  c.range_noise_rel = 0.0;
  c.bearing_noise_rad = 0.0;
  c.recognition_rate = 1.0;
  c.false_positive_rate = 0.0;
  mocks::PerceptOracle oracle(world, poles(), c, 1);
  std::array<field::LandmarkObservation, 8> out{};
  const auto n = oracle.observe(hal::Timestamp::from_seconds(0.5), out);
  ASSERT_EQ(n, 2u);  // ahead, and at 45 degrees; not behind, not 4.9 m away
  EXPECT_EQ(out[0].index, 0u);
  EXPECT_DOUBLE_EQ(out[0].range_m, 2.0);
  EXPECT_DOUBLE_EQ(out[0].bearing_rad, 0.0);
  EXPECT_EQ(out[1].index, 1u);
  EXPECT_NEAR(out[1].range_m, std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(out[1].bearing_rad, std::numbers::pi / 4.0, 1e-12);
  EXPECT_EQ(out[0].stamp, hal::Timestamp::from_seconds(0.5));
  // Panning the head to look behind swaps what is in view.
  world.command_head(world.time(), std::numbers::pi, 0.0, 100.0);
  const auto m = oracle.observe(hal::Timestamp::from_seconds(1.0), out);
  ASSERT_EQ(m, 1u);
  EXPECT_EQ(out[0].index, 2u);
}

TEST(PerceptOracle, NoiseAndRecognitionHaveTheirConfiguredRates) {
  mocks::SimWorld world(world_config());
  mocks::PerceptOracleConfig c;
  c.fov_rad = 0.2;  // the pole ahead only (the one 4.9 m away is out of range)
  c.max_range_m = 4.0;
  c.range_noise_rel = 0.05;
  c.bearing_noise_rad = 0.02;
  c.recognition_rate = 0.8;
  c.false_positive_rate = 0.0;
  mocks::PerceptOracle oracle(world, poles(), c, 7);
  std::array<field::LandmarkObservation, 8> out{};
  int seen = 0;
  double sum_r = 0, sq_r = 0, sum_b = 0, sq_b = 0;
  const int calls = 20000;
  for (int i = 0; i < calls; ++i) {
    const auto n = oracle.observe(hal::Timestamp::from_seconds(0.001 * i), out);
    ASSERT_LE(n, 1u);
    if (n == 0) continue;
    ASSERT_EQ(out[0].index, 0u);
    ++seen;
    sum_r += out[0].range_m - 2.0;
    sq_r += (out[0].range_m - 2.0) * (out[0].range_m - 2.0);
    sum_b += out[0].bearing_rad;
    sq_b += out[0].bearing_rad * out[0].bearing_rad;
  }
  EXPECT_NEAR(static_cast<double>(seen) / calls, 0.8, 0.01);
  EXPECT_NEAR(sum_r / seen, 0.0, 0.003);
  EXPECT_NEAR(std::sqrt(sq_r / seen), 0.10, 0.005);  // 5 % of 2 m
  EXPECT_NEAR(sum_b / seen, 0.0, 0.001);
  EXPECT_NEAR(std::sqrt(sq_b / seen), 0.02, 0.001);
  EXPECT_DOUBLE_EQ(out[0].range_std_m, 0.05 * 2.0);
}

TEST(PerceptOracle, FalsePositivesComeAtTheirRateWithinTheView) {
  mocks::SimWorld world(world_config());
  mocks::PerceptOracleConfig c;
  c.recognition_rate = 0.0;  // nothing true is reported: all that comes is made up
  c.false_positive_rate = 0.1;
  mocks::PerceptOracle oracle(world, poles(), c, 9);
  std::array<field::LandmarkObservation, 8> out{};
  int made_up = 0;
  const int calls = 20000;
  for (int i = 0; i < calls; ++i) {
    const auto n = oracle.observe(hal::Timestamp::from_seconds(0.001 * i), out);
    ASSERT_LE(n, 1u);
    if (n == 1) {
      ++made_up;
      EXPECT_LE(std::abs(out[0].bearing_rad), c.fov_rad / 2.0);
      EXPECT_LE(out[0].range_m, c.max_range_m);
    }
  }
  EXPECT_NEAR(static_cast<double>(made_up) / calls, 0.1, 0.01);
}

TEST(PerceptOracle, AWallHidesWhatIsBehindIt) {
  mocks::SimWorld world(world_config());
  field::Field f = poles();
  f.walls.push_back({{1.5, -1.0}, {1.5, 1.0}, 2.0, {}});  // between the robot and the pole 2 m ahead
  mocks::PerceptOracleConfig c;
  c.fov_rad = 0.2;
  c.max_range_m = 4.0;
  c.recognition_rate = 1.0;
  c.false_positive_rate = 0.0;
  mocks::PerceptOracle oracle(world, f, c, 5);
  std::array<field::LandmarkObservation, 4> out{};
  EXPECT_EQ(oracle.observe(hal::Timestamp::from_seconds(0.1), out), 0u);
}

TEST(PerceptOracle, ACodedLandmarkIsSeenOnlyFromItsPrintedSide) {
  mocks::SimWorld world(world_config());
  field::Field f;
  f.length_m = 10.0;
  f.width_m = 10.0;
  f.coded_landmarks.push_back({"q", "id=1", {2.0, 0.0, 0.3}, std::numbers::pi, 0.2});  // faces -x: the robot
  f.coded_landmarks.push_back({"r", "id=2", {2.0, 0.1, 0.3}, 0.0, 0.2});               // faces away
  mocks::PerceptOracleConfig c;
  c.recognition_rate = 1.0;
  c.false_positive_rate = 0.0;
  mocks::PerceptOracle oracle(world, f, c, 3);
  std::array<field::LandmarkObservation, 4> out{};
  ASSERT_EQ(oracle.observe(hal::Timestamp::from_seconds(0.1), out), 1u);
  EXPECT_EQ(out[0].kind, field::LandmarkKind::coded);
  EXPECT_EQ(out[0].index, 0u);
}
