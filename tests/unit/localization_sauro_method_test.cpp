// The SAURO method as the robot runs it (localization/sauro_method.hpp): a frame's spots and
// the compass to a fix, each spot matched to its beacon by the direction the fused estimate
// predicts. In the paper's room (boards/fields/sauro-lab.toml) at Table 1's stops, with
// exact bearings; spots out of order, a stray spot, an estimate too uncertain to tell the
// beacons apart, too few spots; no allocation.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "heap_counter.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/localization/sauro_method.hpp"

#include <Eigen/LU>

namespace hal = touchline::hal;
namespace loc = touchline::localization;
namespace vision = touchline::vision;

namespace {
constexpr double kForward = 0.05;  // boards/sim-sauro.toml's camera mount
const hal::Timestamp kStamp = hal::Timestamp::from_seconds(3.0);

std::vector<Eigen::Vector2d> lab_beacons() {
  const auto f = touchline::boards::load_field(std::string(TOUCHLINE_SOURCE_DIR) + "/boards/fields/sauro-lab.toml");
  std::vector<Eigen::Vector2d> out;
  for (const auto& b : f.beacons) out.emplace_back(b.position[0], b.position[1]);
  return out;
}

// Table 1's eight stops in the field's frame (boards/paths/sauro-table1.csv).
const std::vector<Eigen::Vector2d> kStops = {{-4.046, -1.593}, {-3.205, 0.238}, {-1.403, -1.326}, {-0.736, -1.000},
                                             {-0.731, 0.357},  {0.828, -0.902}, {1.825, 0.665},   {2.357, 1.812}};

// The exact bearings, from the camera's pivot, of `landmarks` seen from `robot`.
vision::Percepts spots_from(const hal::Pose2& robot, const std::vector<Eigen::Vector2d>& landmarks) {
  vision::Percepts p;
  p.outcome = vision::FrameOutcome::processed;
  p.capture_time = kStamp;
  const double cx = robot.x_m + kForward * std::cos(robot.theta_rad);
  const double cy = robot.y_m + kForward * std::sin(robot.theta_rad);
  for (const auto& l : landmarks) {
    auto& s = p.beacons[p.beacon_count++];
    s.bearing_rad = hal::wrap_angle(std::atan2(l.y() - cy, l.x() - cx) - robot.theta_rad);
  }
  return p;
}

loc::PoseEstimate estimate_at(const hal::Pose2& pose, double std_m, double std_rad = 0.03) {
  loc::PoseEstimate e;
  e.pose = pose;
  e.covariance = {std_m * std_m, 0, 0, 0, std_m * std_m, 0, 0, 0, std_rad * std_rad};
  return e;
}

struct Lab {
  std::vector<Eigen::Vector2d> beacons = lab_beacons();
  loc::SauroMethodConfig config() const {
    loc::SauroMethodConfig c;
    c.beacons = beacons;
    c.camera_forward_m = kForward;
    c.bearing_std_rad = 0.001;
    c.compass_std_rad = 0.01;
    return c;
  }
};

hal::Pose2 facing_the_leds(const Eigen::Vector2d& at) {
  return {at.x(), at.y(), std::atan2(-0.071 - at.y(), 4.990 - at.x()) + 0.1};
}
}  // namespace

TEST(SauroMethod, ExactAtThePapersStopsByTheEllipseAndByLeastSquares) {
  Lab s;
  for (const auto solver : {loc::SauroSolver::ellipse, loc::SauroSolver::least_squares}) {
    auto c = s.config();
    c.solver = solver;
    loc::SauroMethod method(c);
    for (const auto& at : kStops) {
      const hal::Pose2 truth = facing_the_leds(at);
      const auto p = spots_from(truth, s.beacons);
      const hal::CompassSample compass{truth.theta_rad, 0.0, kStamp};
      // The estimate 11 cm off, and saying so: the beacons are still told apart.
      const auto e = estimate_at({truth.x_m + 0.1, truth.y_m - 0.05, truth.theta_rad}, 0.1);
      const loc::PoseFix f = method.locate({kStamp, &p, &compass, &e});
      SCOPED_TRACE(::testing::Message() << "stop at " << at.x() << ", " << at.y());
      ASSERT_TRUE(f.valid()) << loc::describe(f.status);
      EXPECT_EQ(f.method, solver == loc::SauroSolver::ellipse ? loc::FixMethod::sauro_three_landmarks
                                                              : loc::FixMethod::sauro_least_squares);
      EXPECT_EQ(f.landmarks, 3);
      EXPECT_EQ(f.stamp, kStamp);
      // The robot's centre, not the camera's: 5 cm behind it.
      EXPECT_NEAR(f.estimate.pose.x_m, truth.x_m, 1e-6);
      EXPECT_NEAR(f.estimate.pose.y_m, truth.y_m, 1e-6);
      EXPECT_NEAR(hal::wrap_angle(f.estimate.pose.theta_rad - truth.theta_rad), 0.0, 1e-6);
    }
    EXPECT_EQ(method.counters().spots_matched, 24u);
    EXPECT_EQ(method.counters().spots_ambiguous + method.counters().spots_unmatched, 0u);
  }
}

TEST(SauroMethod, ACompassErrorMovesTheEllipsesFixByAboutTheRangeTimesTheError) {
  // The paper's weak point, which the goal's measurement meets: its heading is the
  // compass's, so a heading error turns every sight line about its landmark and the fix
  // about the landmarks. 1 degree at Table 1's first stop (9.2 m from the LEDs) is 16 cm.
  Lab s;
  loc::SauroMethod method(s.config());
  const hal::Pose2 truth = facing_the_leds(kStops[0]);
  const auto p = spots_from(truth, s.beacons);
  const double error = 1.0 * std::numbers::pi / 180.0;
  const hal::CompassSample compass{truth.theta_rad + error, 0.0, kStamp};
  const auto e = estimate_at(truth, 0.1);
  const loc::PoseFix f = method.locate({kStamp, &p, &compass, &e});
  ASSERT_TRUE(f.valid());
  const double off = std::hypot(f.estimate.pose.x_m - truth.x_m, f.estimate.pose.y_m - truth.y_m);
  EXPECT_NEAR(off, 9.2 * error, 0.02);
  // With the heading off the three sight lines no longer meet in one point, but nearly:
  // the ellipse grows a little, far less than the error, and does not cover the truth.
  const double sx = std::sqrt(f.estimate.cov(0, 0)), sy = std::sqrt(f.estimate.cov(1, 1));
  EXPECT_LT(std::max(sx, sy), off / 3.0);
  const double dx = f.estimate.pose.x_m - truth.x_m, dy = f.estimate.pose.y_m - truth.y_m;
  EXPECT_GT(dx * dx / (sx * sx) + dy * dy / (sy * sy), 1.0);
}

TEST(SauroMethod, SpotsInAnyOrderAndAStraySpotAreMatchedByDirection) {
  Lab s;
  loc::SauroMethod method(s.config());
  const hal::Pose2 truth = facing_the_leds(kStops[3]);
  // L3, a lamp 1.5 m below L1 on the same wall, L1, L2.
  auto p = spots_from(truth, {s.beacons[2], {4.99, -2.6}, s.beacons[0], s.beacons[1]});
  const hal::CompassSample compass{truth.theta_rad, 0.0, kStamp};
  const auto e = estimate_at(truth, 0.1);
  const loc::PoseFix f = method.locate({kStamp, &p, &compass, &e});
  ASSERT_TRUE(f.valid());
  EXPECT_NEAR(f.estimate.pose.x_m, truth.x_m, 1e-6);
  EXPECT_NEAR(f.estimate.pose.y_m, truth.y_m, 1e-6);
  EXPECT_EQ(method.counters().spots_matched, 3u);
  EXPECT_EQ(method.counters().spots_unmatched, 1u);
  // The pair fixes are always L1-L2, L2-L3, L1-L3 whatever the spots' order.
  for (const auto& a : method.last_triangle().pair_fixes) EXPECT_NEAR(a.x(), truth.x_m + kForward * std::cos(truth.theta_rad), 1e-6);
}

TEST(SauroMethod, AnEstimateTooUncertainToTellTheBeaconsApartGivesNoFixNotAWrongOne) {
  Lab s;
  loc::SauroMethod method(s.config());
  // 9.2 m from LEDs 1 m apart: 6 degrees between them. An estimate of 1 m standard
  // deviation predicts each direction to about 6 degrees: every spot has two candidates.
  const hal::Pose2 truth = facing_the_leds(kStops[0]);
  const auto p = spots_from(truth, s.beacons);
  const hal::CompassSample compass{truth.theta_rad, 0.0, kStamp};
  const auto vague = estimate_at(truth, 1.0);
  const loc::PoseFix f = method.locate({kStamp, &p, &compass, &vague});
  EXPECT_FALSE(f.valid());
  EXPECT_EQ(f.status, loc::FixStatus::too_few_landmarks);
  EXPECT_EQ(method.counters().spots_matched, 0u);
  EXPECT_EQ(method.counters().spots_unmatched, 3u);  // each spot had two or three beacons in its gate
  // Confident but 1 m wrong across the line of sight: the spots fall outside every gate
  // or into a neighbour's; what is used is never a wrong three-beacon fix.
  const auto wrong = estimate_at({truth.x_m, truth.y_m + 1.0, truth.theta_rad}, 0.05);
  const loc::PoseFix g = method.locate({kStamp, &p, &compass, &wrong});
  if (g.valid()) {
    EXPECT_LT(g.landmarks, 3);
  } else {
    EXPECT_EQ(g.status, loc::FixStatus::too_few_landmarks);
  }
}

TEST(SauroMethod, TwoSpotsGiveTheSectionTwoFixAndFewerNone) {
  Lab s;
  loc::SauroMethod method(s.config());
  const hal::Pose2 truth = facing_the_leds(kStops[6]);
  const hal::CompassSample compass{truth.theta_rad, 0.0, kStamp};
  const auto e = estimate_at(truth, 0.1);
  const auto two = spots_from(truth, {s.beacons[0], s.beacons[2]});
  const loc::PoseFix f = method.locate({kStamp, &two, &compass, &e});
  ASSERT_TRUE(f.valid());
  EXPECT_EQ(f.method, loc::FixMethod::sauro_two_landmarks);
  EXPECT_NEAR(f.estimate.pose.x_m, truth.x_m, 1e-6);
  EXPECT_NEAR(f.estimate.pose.y_m, truth.y_m, 1e-6);
  const auto one = spots_from(truth, {s.beacons[1]});
  EXPECT_EQ(method.locate({kStamp, &one, &compass, &e}).status, loc::FixStatus::too_few_landmarks);
  // Nothing to work on: no frame, no spot, no compass or no estimate.
  const auto none = spots_from(truth, {});
  EXPECT_EQ(method.locate({kStamp, nullptr, &compass, &e}).status, loc::FixStatus::no_measurement);
  EXPECT_EQ(method.locate({kStamp, &none, &compass, &e}).status, loc::FixStatus::no_measurement);
  EXPECT_EQ(method.locate({kStamp, &two, nullptr, &e}).status, loc::FixStatus::no_measurement);
  EXPECT_EQ(method.locate({kStamp, &two, &compass, nullptr}).status, loc::FixStatus::no_measurement);
}

TEST(SauroMethod, LocateDoesNotAllocateAndBadConfigurationsThrow) {
  Lab s;
  loc::SauroMethod method(s.config());
  const hal::Pose2 truth = facing_the_leds(kStops[4]);
  const auto p = spots_from(truth, s.beacons);
  const hal::CompassSample compass{truth.theta_rad, 0.0, kStamp};
  const auto e = estimate_at(truth, 0.1);
  const auto before = touchline::testing::heap_allocations();
  for (int i = 0; i < 100; ++i) (void)method.locate({kStamp, &p, &compass, &e});
  EXPECT_EQ(touchline::testing::heap_allocations(), before);
  auto c = s.config();
  c.beacons = std::span<const Eigen::Vector2d>(s.beacons.data(), 1);
  EXPECT_THROW(loc::SauroMethod{c}, std::invalid_argument);
  c = s.config();
  c.gate_sigmas = 0.0;
  EXPECT_THROW(loc::SauroMethod{c}, std::invalid_argument);
}

TEST(SauroMethod, TwoSpotsAndAHeadingTooUncertainToSayWhichTwoAreATie) {
  // At Table 1's first stop the LEDs are 6 degrees apart. Two spots seen: with the compass
  // good to 0.6 degrees they are the two the estimate predicts; with the board's 2.5 degrees
  // (its bias included), "L1 and L2" and "L2 and L3" both fit: a tie, so no fix.
  Lab s;
  const hal::Pose2 truth = facing_the_leds(kStops[0]);
  const auto two = spots_from(truth, {s.beacons[0], s.beacons[1]});
  const hal::CompassSample compass{truth.theta_rad, 0.0, kStamp};
  const auto e = estimate_at(truth, 0.05);
  loc::SauroMethod sure(s.config());
  EXPECT_TRUE(sure.locate({kStamp, &two, &compass, &e}).valid());
  auto c = s.config();
  c.compass_std_rad = 2.5 * std::numbers::pi / 180.0;
  loc::SauroMethod unsure(c);
  const loc::PoseFix f = unsure.locate({kStamp, &two, &compass, &e});
  EXPECT_EQ(f.status, loc::FixStatus::too_few_landmarks);
  EXPECT_EQ(unsure.counters().spots_ambiguous, 2u);
  // All three seen, the pattern is unique whatever the heading's uncertainty.
  const auto three = spots_from(truth, s.beacons);
  EXPECT_TRUE(unsure.locate({kStamp, &three, &compass, &e}).valid());
}

TEST(SauroMethod, TheFilterIsGivenTheEllipseWithTheHeadingsShare) {
  // The compass 1 degree off, its standard deviation 1 degree: the error it causes is one
  // standard deviation of the fusable covariance, and far more of the paper's ellipse.
  Lab s;
  auto c = s.config();
  const double one_deg = std::numbers::pi / 180.0;
  c.compass_std_rad = one_deg;
  loc::SauroMethod method(c);
  for (const auto& at : {kStops[0], kStops[4], kStops[7]}) {
    const hal::Pose2 truth = facing_the_leds(at);
    const auto p = spots_from(truth, s.beacons);
    const hal::CompassSample compass{truth.theta_rad + one_deg, 0.0, kStamp};
    const auto e = estimate_at(truth, 0.1);
    const loc::PoseFix f = method.locate({kStamp, &p, &compass, &e});
    ASSERT_TRUE(f.valid());
    const loc::PoseFix g = method.fusable(f);
    ASSERT_TRUE(g.valid());
    EXPECT_EQ(g.stamp, f.stamp);
    EXPECT_EQ(g.estimate.pose.x_m, f.estimate.pose.x_m);
    EXPECT_EQ(g.estimate.pose.y_m, f.estimate.pose.y_m);
    const Eigen::Vector3d err(f.estimate.pose.x_m - truth.x_m, f.estimate.pose.y_m - truth.y_m,
                              hal::wrap_angle(f.estimate.pose.theta_rad - truth.theta_rad));
    const Eigen::Matrix3d wide = loc::covariance_matrix(g.estimate);
    const Eigen::Matrix3d paper = loc::covariance_matrix(f.estimate);
    // The error lies along the heading's direction: (nearly) one sigma of the fusable
    // covariance; the pseudo-inverse along that direction, as the covariance is nearly flat
    // across it with exact bearings.
    const Eigen::Matrix2d w2 = wide.topLeftCorner<2, 2>();
    const Eigen::Vector2d e2 = err.head<2>();
    const double along = e2.dot(w2 * e2) / e2.squaredNorm();  // the variance along the error
    // (A little under one: the ellipse's own spread adds to the heading's share.)
    const double sigmas2 = e2.squaredNorm() / along;
    const double paper_nees = e2.dot(paper.topLeftCorner<2, 2>().inverse() * e2);
    std::printf("stop at %.2f, %.2f: error %.3f m, %.2f sigma^2 of the fusable covariance, %.1f of the ellipse\n", at.x(),
                at.y(), e2.norm(), sigmas2, paper_nees);
    EXPECT_GT(sigmas2, 0.7);
    EXPECT_LT(sigmas2, 1.05);
    EXPECT_GT(paper_nees, 5.0);
    EXPECT_NEAR(wide(2, 2), one_deg * one_deg, 1e-12);
  }
}
