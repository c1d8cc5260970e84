// Ball Blaster localization (paper 004, section 5): the goal corners of the report's field,
// the triangulation of 5.2.1 on pixels rendered by the exact pinhole geometry
// (mocks::camera_pose, hal::project: an implementation independent of the one under
// test), the Jacobians of 5.1, 5.2.1 and 5.2.2 against numeric ones, the filter on exact
// measurements, and its consistency (NEES) with wheel slip and pixel noise along a driven
// path, beside the fusing filter fed with the same triangulation.
//
// The percept oracle reports goals by their centre (range and bearing), not their
// corners, and has no pixel noise, so the noisy runs here make their own: the true wheel
// travels off by the report's Gaussian of variance k|ds|, and each corner's exact pixel
// off by an isotropic Gaussian.

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <random>
#include <string>

#include "heap_counter.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/localization/ballblaster_ekf.hpp"
#include "touchline/localization/fusing_filter.hpp"
#include "touchline/localization/geometry.hpp"
#include "touchline/localization/midstep_motion.hpp"
#include "touchline/localization/wheel_odometry.hpp"
#include "touchline/mocks/scene_renderer.hpp"

namespace hal = touchline::hal;
namespace loc = touchline::localization;
namespace field = touchline::field;
namespace mocks = touchline::mocks;

namespace {

constexpr double kMm = 0.001;
constexpr double kTenthDeg = 0.1 * std::numbers::pi / 180.0;
constexpr double kPi = std::numbers::pi;

field::Field ballblaster_field() {
  return touchline::boards::load_field(std::string(TOUCHLINE_SOURCE_DIR) + "/boards/fields/ballblaster.toml");
}

// The report's camera: 75 mm above the floor; a 320x240 webcam with a 60 degree view and
// some barrel distortion, its pan axis 3 cm ahead of the robot's centre.
loc::BallBlasterCamera camera(bool distorted = true) {
  loc::BallBlasterCamera c;
  c.intrinsics = hal::CameraIntrinsics::from_fov(320, 240, 60.0 * kPi / 180.0);
  if (distorted) {
    c.intrinsics.k1 = -0.12;
    c.intrinsics.k2 = 0.02;
  }
  c.height_m = 0.075;
  c.forward_m = 0.03;
  return c;
}

// Where the camera sees a point of the floor, by the renderer's geometry; nullopt outside
// the image.
std::optional<hal::Pixel> render(const loc::BallBlasterCamera& cam, const hal::Pose2& robot, double pan, double tilt,
                                 const Eigen::Vector2d& point) {
  const auto pose = mocks::camera_pose(robot, {cam.forward_m, cam.height_m}, pan, tilt);
  const auto pc = mocks::to_camera_frame(pose, {point(0), point(1), 0.0});
  if (!(pc[2] > 0.01)) return std::nullopt;
  const auto px = hal::project(cam.intrinsics, pc);
  if (!px) return std::nullopt;
  const auto& k = cam.intrinsics;
  if ((*px)[0] < 0.0 || (*px)[0] > k.width - 1.0 || (*px)[1] < 0.0 || (*px)[1] > k.height - 1.0) return std::nullopt;
  return px;
}

// The corner in the robot's frame, from the truth.
Eigen::Vector2d relative(const hal::Pose2& robot, const Eigen::Vector2d& w) {
  const double c = std::cos(robot.theta_rad), s = std::sin(robot.theta_rad);
  const double dx = w(0) - robot.x_m, dy = w(1) - robot.y_m;
  return {dx * c + dy * s, -dx * s + dy * c};
}

loc::PoseEstimate start_at(const hal::Pose2& p, double std_xy, double std_theta) {
  loc::PoseEstimate e;
  e.pose = p;
  e.covariance = {std_xy * std_xy, 0, 0, 0, std_xy * std_xy, 0, 0, 0, std_theta * std_theta};
  return e;
}

// The head's pan that looks at the nearer goal, within +-100 degrees.
double pan_to_goal(const hal::Pose2& robot, double goal_x) {
  const double a = hal::wrap_angle(std::atan2(-robot.y_m, goal_x - robot.x_m) - robot.theta_rad);
  return std::clamp(a, -1.75, 1.75);
}

}  // namespace

TEST(BallBlasterCorners, TheFourCornersOfTheReportsField) {
  const auto corners = loc::goal_corners(ballblaster_field());
  // Facing the yellow goal (+x) from the field, left is +y; facing the blue one (-x), -y.
  const std::array<std::array<double, 2>, 4> expected{{{0.915, 0.25}, {0.915, -0.25}, {-0.915, -0.25}, {-0.915, 0.25}}};
  const std::array<loc::GoalColour, 4> colours{loc::GoalColour::yellow, loc::GoalColour::yellow, loc::GoalColour::blue,
                                               loc::GoalColour::blue};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(corners[i].colour, colours[i]);
    EXPECT_EQ(corners[i].side, i % 2 == 0 ? loc::GoalSide::left : loc::GoalSide::right);
    EXPECT_NEAR(corners[i].position(0), expected[i][0], 1e-12) << i;
    EXPECT_NEAR(corners[i].position(1), expected[i][1], 1e-12) << i;
  }
}

TEST(BallBlasterCorners, AFieldWithoutBothGoalsIsAClearError) {
  auto f = ballblaster_field();
  f.goals.pop_back();  // the yellow one
  try {
    (void)loc::goal_corners(f);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'ballblaster' has no yellow goal"), std::string::npos) << e.what();
  }
  f = ballblaster_field();
  f.goals[0].width_m = 0.0;
  EXPECT_THROW((void)loc::goal_corners(f), std::invalid_argument);
}

// 5.2.1 on exact pixels: every corner in view from a grid of poses, pans and tilts, with
// and without distortion, triangulates to its true range and bearing.
TEST(BallBlasterTriangulation, ExactPixelsGiveTheTrueRangeAndBearing) {
  const auto corners = loc::goal_corners(ballblaster_field());
  int seen = 0;
  double worst_range = 0.0, worst_bearing = 0.0;
  for (const bool distorted : {false, true}) {
    const auto cam = camera(distorted);
    for (double x = -0.6; x <= 0.61; x += 0.3)
      for (double y = -0.4; y <= 0.41; y += 0.2)
        for (double theta = -kPi; theta < kPi; theta += kPi / 6)
          for (double pan : {-0.8, 0.0, 0.8})
            for (double tilt : {0.0, -0.15}) {
              const hal::Pose2 robot{x, y, theta};
              for (const auto& c : corners) {
                const auto px = render(cam, robot, pan, tilt, c.position);
                if (!px) continue;
                const auto o = loc::observe_corner(cam, *px, pan, tilt, 0.5, 0.002, hal::Timestamp{});
                ASSERT_TRUE(o) << "corner in view but not triangulated";
                const Eigen::Vector2d truth = relative(robot, c.position);
                const double dr = std::abs(o->position.norm() - truth.norm());
                const double db = std::abs(
                    hal::wrap_angle(std::atan2(o->position(1), o->position(0)) - std::atan2(truth(1), truth(0))));
                worst_range = std::max(worst_range, dr);
                worst_bearing = std::max(worst_bearing, db);
                ++seen;
              }
            }
  }
  EXPECT_GT(seen, 300);
  EXPECT_LT(worst_range, kMm);
  EXPECT_LT(worst_bearing, kTenthDeg);
  std::printf("triangulation: %d corners, worst range error %.3g mm, bearing %.3g deg\n", seen, worst_range / kMm,
              worst_bearing * 180.0 / kPi);
}

TEST(BallBlasterTriangulation, ARayAboveTheFloorOrBadInputIsRefused) {
  const auto cam = camera();
  // The principal point of an untilted camera looks along the horizon.
  const hal::Pixel centre{cam.intrinsics.cx, cam.intrinsics.cy};
  EXPECT_FALSE(loc::observe_corner(cam, centre, 0.0, 0.0, 0.5, 0.0, hal::Timestamp{}));
  EXPECT_FALSE(loc::observe_corner(cam, {160.0, 10.0}, 0.0, 0.0, 0.5, 0.0, hal::Timestamp{}));  // above it
  EXPECT_TRUE(loc::observe_corner(cam, {160.0, 200.0}, 0.0, 0.0, 0.5, 0.0, hal::Timestamp{}));
  EXPECT_FALSE(loc::observe_corner(cam, {NAN, 200.0}, 0.0, 0.0, 0.5, 0.0, hal::Timestamp{}));
  EXPECT_FALSE(loc::observe_corner(cam, {160.0, 200.0}, 0.0, 0.0, -1.0, 0.0, hal::Timestamp{}));
  EXPECT_FALSE(loc::observe_corner({0.0, 0.1}, 0.0, 0.0, Eigen::Matrix3d::Identity(), hal::Timestamp{}));  // h = 0
}

// grad f_f as the report prints it, against central differences of f_f.
TEST(BallBlasterJacobians, TriangulationMatchesNumeric) {
  for (double alpha : {-2.5, -0.7, 0.0, 0.3, 1.2, 3.0})
    for (double beta : {0.03, 0.1, 0.4, 1.0})
      for (double h : {0.075, 0.3}) {
        const auto j = loc::triangulation_jacobian(alpha, beta, h);
        Eigen::Matrix<double, 2, 3> n;
        const double e = 1e-6;
        const Eigen::Vector3d at(alpha, beta, h);
        for (int c = 0; c < 3; ++c) {
          Eigen::Vector3d lo = at, hi = at;
          lo(c) -= e;
          hi(c) += e;
          n.col(c) = (loc::triangulate(hi(0), hi(1), hi(2)) - loc::triangulate(lo(0), lo(1), lo(2))) / (2 * e);
        }
        EXPECT_LT((j - n).norm(), 1e-6 * (1.0 + n.norm())) << alpha << " " << beta << " " << h;
      }
}

// grad f_pred of 5.2.2 against central differences of p_C over the pose.
TEST(BallBlasterJacobians, MeasurementPredictionMatchesNumeric) {
  const auto corners = loc::goal_corners(ballblaster_field());
  for (const hal::Pose2 p : {hal::Pose2{0.1, -0.2, 0.4}, hal::Pose2{-0.5, 0.3, -2.8}, hal::Pose2{0.7, 0.0, 1.6}}) {
    loc::BallBlasterEkf f({}, corners);
    ASSERT_EQ(f.reset(start_at(p, 0.1, 0.2)), loc::FilterOutcome::accepted);
    for (std::size_t i = 0; i < 4; ++i) {
      const auto pred = f.predict_corner(i);
      EXPECT_LT((pred.position - relative(p, corners[i].position)).norm(), 1e-12);
      Eigen::Matrix<double, 2, 3> n;
      const double e = 1e-6;
      for (int c = 0; c < 3; ++c) {
        hal::Pose2 lo = p, hi = p;
        (c == 0 ? lo.x_m : c == 1 ? lo.y_m : lo.theta_rad) -= e;
        (c == 0 ? hi.x_m : c == 1 ? hi.y_m : hi.theta_rad) += e;
        n.col(c) = (relative(hi, corners[i].position) - relative(lo, corners[i].position)) / (2 * e);
      }
      EXPECT_LT((pred.jacobian - n).norm(), 1e-7) << i;
      EXPECT_LT((pred.covariance - n * f.covariance() * n.transpose()).norm(), 1e-9);
    }
  }
}

// 5.1: one prediction's covariance is grad_p f Sigma_p grad_p f^T + grad_d f Sigma_d grad_d f^T
// with both Jacobians of f(x, y, theta, ds_r, ds_l) taken numerically.
TEST(BallBlasterJacobians, PredictionMatchesNumericJacobiansOfTheReportsModel) {
  const double b = 0.15, k_m = 0.0005;
  const auto f_model = [b](const Eigen::Matrix<double, 5, 1>& a) {
    const double ds = (a(3) + a(4)) / 2, dth = (a(3) - a(4)) / b;
    return Eigen::Vector3d(a(0) + ds * std::cos(a(2) + dth / 2), a(1) + ds * std::sin(a(2) + dth / 2), a(2) + dth);
  };
  const auto corners = loc::goal_corners(ballblaster_field());
  loc::BallBlasterEkf f({}, corners);
  ASSERT_DOUBLE_EQ(f.config().k_m(), k_m);
  loc::PoseEstimate s = start_at({0.2, -0.1, 0.7}, 0.02, 0.05);
  s.covariance[1] = s.covariance[3] = 1e-4;  // some correlation
  ASSERT_EQ(f.reset(s), loc::FilterOutcome::accepted);
  const Eigen::Matrix3d p0 = f.covariance();
  const double r = 0.031, l = -0.012;
  ASSERT_EQ(f.predict({r, l}), loc::FilterOutcome::accepted);
  Eigen::Matrix<double, 5, 1> at;
  at << 0.2, -0.1, 0.7, r, l;
  Eigen::Matrix<double, 3, 5> j;
  for (int c = 0; c < 5; ++c) {
    auto lo = at, hi = at;
    lo(c) -= 1e-6;
    hi(c) += 1e-6;
    j.col(c) = (f_model(hi) - f_model(lo)) / 2e-6;
  }
  const Eigen::Matrix3d fp = j.leftCols<3>();
  const Eigen::Matrix<double, 3, 2> fd = j.rightCols<2>();
  const Eigen::Matrix3d expected =
      fp * p0 * fp.transpose() +
      fd * Eigen::Vector2d(k_m * std::abs(r), k_m * std::abs(l)).asDiagonal() * fd.transpose();
  EXPECT_LT((f.covariance() - expected).norm(), 1e-9);
  EXPECT_LT((f.state() - f_model(at)).norm(), 1e-12);
}

// 5.1 is WheelOdometry's model: the same wheel travels give the same pose and covariance,
// and the default k is the same (the report's 0.05, read in centimetres).
TEST(BallBlasterJacobians, PredictionIsWheelOdometrysModel) {
  loc::WheelOdometryConfig oc;
  oc.wheels.base = hal::DriveBase::differential;
  oc.wheels.wheel_count = 2;
  oc.wheels.wheel_radius_m = 0.025;
  oc.wheels.wheel_base_m = 0.15;
  oc.wheels.counts_per_revolution = 1000.0;
  const loc::BallBlasterEkfConfig config;
  ASSERT_DOUBLE_EQ(config.k_m(), oc.k);
  ASSERT_DOUBLE_EQ(config.wheel_base_m, oc.wheels.wheel_base_m);
  loc::WheelOdometry odo(oc);
  loc::BallBlasterEkf f(config, loc::goal_corners(ballblaster_field()));
  const auto start = start_at({0.1, -0.2, 0.5}, 0.01, 0.02);
  odo.reset(start);
  ASSERT_EQ(f.reset(start), loc::FilterOutcome::accepted);
  const double metres_per_count = 2 * kPi * 0.025 / 1000.0;
  hal::EncoderSample sample;
  odo.update(sample);
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int> counts(-20, 60);
  for (int i = 0; i < 500; ++i) {
    const int dl = counts(rng), dr = counts(rng);
    sample.counts[0] += dl;  // wheel 0 is the left one
    sample.counts[1] += dr;
    odo.update(sample);
    ASSERT_EQ(f.predict({dr * metres_per_count, dl * metres_per_count}), loc::FilterOutcome::accepted);
  }
  const auto a = odo.estimate(), b = f.estimate();
  EXPECT_NEAR(a.pose.x_m, b.pose.x_m, 1e-12);
  EXPECT_NEAR(a.pose.y_m, b.pose.y_m, 1e-12);
  EXPECT_NEAR(hal::wrap_angle(a.pose.theta_rad - b.pose.theta_rad), 0.0, 1e-12);
  for (std::size_t i = 0; i < 9; ++i)
    EXPECT_NEAR(a.covariance[i], b.covariance[i], 1e-12 + 1e-9 * std::abs(a.covariance[i])) << i;
  EXPECT_GT(b.cov(2, 2), 1e-3);  // it did grow
}

// Sigma_f = grad f_f Sigma_abh grad f_f^T against the scatter of corners triangulated from
// noisy pixels: at 0.5 and 1 m, the squared Mahalanobis distance of the error averages 2
// (the point's dimension).
TEST(BallBlasterTriangulation, CovarianceMatchesTheScatterOfNoisyPixels) {
  const auto cam = camera();
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (const double range : {0.5, 1.0}) {
    const hal::Pose2 robot{0.0, 0.0, 0.0};
    const Eigen::Vector2d corner(range, 0.2);
    const auto px = render(cam, robot, 0.1, -0.05, corner);
    ASSERT_TRUE(px);
    const Eigen::Vector2d truth = relative(robot, corner);
    double sum = 0.0;
    const int n = 20000;
    for (int i = 0; i < n; ++i) {
      const hal::Pixel noisy{(*px)[0] + 0.5 * normal(rng), (*px)[1] + 0.5 * normal(rng)};
      const auto o = loc::observe_corner(cam, noisy, 0.1, -0.05, 0.5, 0.0, hal::Timestamp{});
      ASSERT_TRUE(o);
      const Eigen::Vector2d e = o->position - truth;
      sum += e.dot(o->covariance.llt().solve(e));
    }
    const double mean = sum / n;
    EXPECT_NEAR(mean, 2.0, 0.15) << "at " << range << " m";
    std::printf("Sigma_f at %.1f m: mean squared Mahalanobis distance %.3f (2 expected)\n", range, mean);
  }
}

// The range-bearing form for the fusing filter: exact on exact pixels, and its covariance
// is Sigma_f carried through d(range, bearing)/d p_f (checked numerically).
TEST(BallBlasterTriangulation, RangeBearingForTheFusingFilter) {
  const auto cam = camera();
  const auto corners = loc::goal_corners(ballblaster_field());
  const hal::Pose2 robot{-0.2, 0.1, 0.3};
  const double pan = pan_to_goal(robot, 0.915);
  int n = 0;
  for (const auto& c : corners) {
    const auto px = render(cam, robot, pan, -0.05, c.position);
    if (!px) continue;
    ++n;
    const auto m = loc::corner_range_bearing(cam, *px, pan, -0.05, 0.5, 0.002, c.position, hal::Timestamp{});
    ASSERT_TRUE(m);
    const Eigen::Vector2d t = relative(robot, c.position);
    EXPECT_NEAR(m->range_m, t.norm(), kMm);
    EXPECT_NEAR(m->bearing_rad, std::atan2(t(1), t(0)), kTenthDeg);
    EXPECT_EQ(m->landmark_x_m, c.position(0));
    const auto o = loc::observe_corner(cam, *px, pan, -0.05, 0.5, 0.002, hal::Timestamp{});
    Eigen::Matrix2d g;
    for (int k = 0; k < 2; ++k) {
      Eigen::Vector2d lo = o->position, hi = o->position;
      lo(k) -= 1e-7;
      hi(k) += 1e-7;
      g.col(k) = (Eigen::Vector2d(hi.norm(), std::atan2(hi(1), hi(0))) -
                  Eigen::Vector2d(lo.norm(), std::atan2(lo(1), lo(0)))) /
                 2e-7;
    }
    const Eigen::Matrix2d expected = g * o->covariance * g.transpose();
    const Eigen::Map<const Eigen::Matrix<double, 2, 2, Eigen::RowMajor>> got(m->covariance.data());
    EXPECT_LT((got - expected).norm(), 1e-6 * expected.norm());
  }
  EXPECT_EQ(n, 2);  // both yellow corners in view
}

// The filter on exact measurements: from 10 cm and 10 degrees off, it finds the pose
// while the robot drives and looks at the goals, to within 1 mm and 0.1 degree.
TEST(BallBlasterEkf, ExactMeasurementsRecoverThePose) {
  const auto cam = camera();
  const auto corners = loc::goal_corners(ballblaster_field());
  const double b = 0.15;
  hal::Pose2 truth{0.4, 0.0, kPi / 2};
  loc::BallBlasterEkf f({}, corners);
  ASSERT_EQ(f.reset(start_at({truth.x_m - 0.1, truth.y_m + 0.1, truth.theta_rad + 0.17}, 0.1, 0.2)),
            loc::FilterOutcome::accepted);
  int updates = 0;
  for (int step = 0; step < 600; ++step) {
    const double ds = 0.004, dth = ds / 0.4;  // a circle of 40 cm about the centre
    const loc::WheelTravel w{ds + dth * b / 2, ds - dth * b / 2};
    const auto m = loc::midstep_motion(truth.theta_rad, ds, 0.0, dth);
    truth = {truth.x_m + m.step(0), truth.y_m + m.step(1), hal::wrap_angle(truth.theta_rad + dth)};
    ASSERT_EQ(f.predict(w), loc::FilterOutcome::accepted);
    if (step % 3 != 2) continue;
    const double goal_x = (step / 150) % 2 == 0 ? 0.915 : -0.915;
    const double pan = pan_to_goal(truth, goal_x), tilt = -0.05;
    for (const auto& c : corners) {
      const auto px = render(cam, truth, pan, tilt, c.position);
      if (!px) continue;
      auto o = loc::observe_corner(cam, *px, pan, tilt, 0.5, 0.001, hal::Timestamp{});
      ASSERT_TRUE(o);
      o->colour = c.colour;
      o->side = c.side;
      const auto r = f.update(*o);
      if (r.outcome == loc::FilterOutcome::accepted) ++updates;
      EXPECT_EQ(r.corner, static_cast<std::size_t>(&c - corners.data()));
    }
  }
  const double ex = f.state()(0) - truth.x_m, ey = f.state()(1) - truth.y_m;
  const double et = hal::wrap_angle(f.state()(2) - truth.theta_rad);
  EXPECT_GT(updates, 200);
  EXPECT_LT(std::hypot(ex, ey), kMm);
  EXPECT_LT(std::abs(et), kTenthDeg);
  EXPECT_EQ(f.health().state, hal::HealthState::ok) << f.health().message;
  std::printf("exact: %d updates, final error %.3g mm, %.3g deg\n", updates, std::hypot(ex, ey) / kMm, et * 180 / kPi);
}

// Matching (5.2.3) and its gate: an observation of unknown identity goes to the corner it
// is near; one where no corner can be, or of a colour whose corners are far, is discarded
// and leaves the state alone; bad input is refused.
TEST(BallBlasterEkf, MatchingPicksTheNearCornerAndGatesAFarObservation) {
  const auto corners = loc::goal_corners(ballblaster_field());
  const hal::Pose2 truth{0.1, 0.05, 0.2};
  loc::BallBlasterEkf f({}, corners);
  ASSERT_EQ(f.reset(start_at(truth, 0.02, 0.03)), loc::FilterOutcome::accepted);
  loc::CornerObservation o;
  o.covariance = Eigen::Matrix2d::Identity() * 1e-4;
  for (std::size_t i = 0; i < 4; ++i) {
    o.position = relative(truth, corners[i].position);
    const auto m = f.match(o);
    EXPECT_EQ(m.outcome, loc::FilterOutcome::accepted);
    EXPECT_EQ(m.corner, i);
    EXPECT_LT(m.mahalanobis2, 1e-9);
  }
  // The yellow right corner's place, labelled blue: the nearest blue corner is 1.8 m away.
  o.position = relative(truth, corners[1].position);
  o.colour = loc::GoalColour::blue;
  const Eigen::Vector3d before = f.state();
  const Eigen::Matrix3d p_before = f.covariance();
  auto m = f.update(o);
  EXPECT_EQ(m.outcome, loc::FilterOutcome::gated);
  EXPECT_GT(m.mahalanobis2, f.config().gate_chi2);
  EXPECT_EQ(f.state(), before);
  EXPECT_EQ(f.covariance(), p_before);
  // Half a metre from every corner.
  o.colour.reset();
  o.position = relative(truth, {0.4, 0.5});
  m = f.update(o);
  EXPECT_EQ(m.outcome, loc::FilterOutcome::gated);
  EXPECT_EQ(f.counters().gated, 2u);
  EXPECT_EQ(f.counters().accepted, 0u);
  // A goal's two corners both plausible: the heading 10 degrees uncertain, the goal 1.1 m
  // away, the side unknown, and the corner seen between them. Ambiguous, so discarded;
  // with the side known, accepted.
  loc::BallBlasterEkf unsure({}, corners);
  ASSERT_EQ(unsure.reset(start_at({-0.2, 0.0, 0.0}, 0.02, 0.17)), loc::FilterOutcome::accepted);
  loc::CornerObservation far;
  far.covariance = Eigen::Matrix2d::Identity() * 1e-4;
  far.position = relative({-0.2, 0.0, 0.0}, {0.915, 0.03});  // nearer the left corner than the right
  far.colour = loc::GoalColour::yellow;
  auto amb = unsure.match(far);
  EXPECT_EQ(amb.outcome, loc::FilterOutcome::gated);
  EXPECT_TRUE(amb.ambiguous);
  EXPECT_EQ(amb.corner, 0u);
  EXPECT_LT(amb.runner_up_mahalanobis2 - amb.mahalanobis2, unsure.config().ambiguity_margin_chi2);
  far.side = loc::GoalSide::left;
  amb = unsure.match(far);
  EXPECT_EQ(amb.outcome, loc::FilterOutcome::accepted);
  EXPECT_FALSE(amb.ambiguous);
  // Bad input.
  o.position(0) = NAN;
  EXPECT_EQ(f.update(o).outcome, loc::FilterOutcome::non_finite);
  o.position = relative(truth, corners[0].position);
  o.covariance(0, 0) = -1.0;
  EXPECT_EQ(f.update(o).outcome, loc::FilterOutcome::bad_covariance);
  EXPECT_EQ(f.predict({NAN, 0.0}), loc::FilterOutcome::non_finite);
  EXPECT_EQ(f.predict({1e300, -1e300}), loc::FilterOutcome::implausible);
  EXPECT_EQ(f.predict({2.5, 2.5}), loc::FilterOutcome::implausible);
  o.covariance = Eigen::Matrix2d::Identity() * 1e-4;
  o.position = {1e300, 1e300};
  EXPECT_EQ(f.update(o).outcome, loc::FilterOutcome::gated);  // far from every corner
  EXPECT_EQ(f.state(), before);
  loc::BallBlasterEkf idle({}, corners);
  EXPECT_EQ(idle.update(o).outcome, loc::FilterOutcome::not_started);
  EXPECT_EQ(idle.predict({0.01, 0.01}), loc::FilterOutcome::not_started);
  EXPECT_EQ(idle.health().state, hal::HealthState::failed);
  loc::PoseEstimate bad = start_at(truth, 0.02, 0.03);
  bad.covariance[0] = 0.0;
  EXPECT_EQ(idle.reset(bad), loc::FilterOutcome::bad_covariance);
  EXPECT_FALSE(idle.started());
  loc::BallBlasterEkfConfig c;
  c.wheel_base_m = 0.0;
  EXPECT_THROW(loc::BallBlasterEkf(c, corners), std::invalid_argument);
}

namespace {

TEST(BallBlasterEkf, HealthSaysWhatIsWrong) {
  const auto corners = loc::goal_corners(ballblaster_field());
  loc::BallBlasterEkf f({}, corners);
  EXPECT_EQ(f.health().state, hal::HealthState::failed);
  const hal::Pose2 truth{0.0, 0.0, 0.0};
  ASSERT_EQ(f.reset(start_at(truth, 0.01, 0.01)), loc::FilterOutcome::accepted);
  EXPECT_EQ(f.health().state, hal::HealthState::ok);
  // Ten observations in a row gated.
  loc::CornerObservation o;
  o.covariance = Eigen::Matrix2d::Identity() * 1e-4;
  o.position = {0.3, 0.3};
  for (int i = 0; i < 9; ++i) ASSERT_EQ(f.update(o).outcome, loc::FilterOutcome::gated);
  EXPECT_EQ(f.health().state, hal::HealthState::ok);
  ASSERT_EQ(f.update(o).outcome, loc::FilterOutcome::gated);
  EXPECT_EQ(f.health().state, hal::HealthState::degraded);
  EXPECT_EQ(f.health().message, "observations discarded in a row");
  o.position = relative(truth, corners[0].position);
  ASSERT_EQ(f.update(o).outcome, loc::FilterOutcome::accepted);
  EXPECT_EQ(f.health().state, hal::HealthState::ok);
  // Dead reckoning alone: the heading's uncertainty grows past 0.5 rad on the spot, turning.
  for (int i = 0; i < 20000 && f.health().state == hal::HealthState::ok; ++i)
    ASSERT_EQ(f.predict({0.01, -0.01}), loc::FilterOutcome::accepted);
  EXPECT_EQ(f.health().state, hal::HealthState::degraded);
  EXPECT_EQ(f.health().message, "heading uncertain");
  // Driving straight, the position's.
  ASSERT_EQ(f.reset(start_at(truth, 0.01, 0.01)), loc::FilterOutcome::accepted);
  for (int i = 0; i < 20000 && f.health().state == hal::HealthState::ok; ++i)
    ASSERT_EQ(f.predict({0.01, 0.01}), loc::FilterOutcome::accepted);
  EXPECT_EQ(f.health().state, hal::HealthState::degraded);
  EXPECT_EQ(f.health().message, "position uncertain");
}

// 10^5 random steps, a fifth of their values garbage (NaN, infinities, 1e300, 1e-300,
// negative or asymmetric covariances, zero): the state stays finite with theta wrapped, the
// covariance finite, and every refusal leaves the state as it was.
TEST(BallBlasterEkf, GarbageNeverBreaksTheState) {
  const auto corners = loc::goal_corners(ballblaster_field());
  loc::BallBlasterEkf f({}, corners);
  ASSERT_EQ(f.reset(start_at({0.0, 0.0, 0.0}, 0.05, 0.1)), loc::FilterOutcome::accepted);
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const std::array<double, 9> garbage{NAN, INFINITY, -INFINITY, 1e300, -1e300, 1e-300, 0.0, -1.0, 5e-324};
  const auto value = [&](double good) {
    return u(rng) < 0.2 ? garbage[static_cast<std::size_t>(u(rng) * garbage.size()) % garbage.size()] : good;
  };
  std::array<int, 12> outcomes{};
  for (int i = 0; i < 100000; ++i) {
    const Eigen::Vector3d x0 = f.state();
    const Eigen::Matrix3d p0 = f.covariance();
    loc::FilterOutcome r;
    if (u(rng) < 0.5) {
      r = f.predict({value(0.01 * u(rng)), value(0.01 * u(rng))});
    } else {
      const auto& c = corners[static_cast<std::size_t>(u(rng) * 4) % 4];
      loc::CornerObservation o;
      const Eigen::Vector2d rel = relative({f.state()(0), f.state()(1), f.state()(2)}, c.position);
      o.position = {value(rel(0) + 0.01 * (u(rng) - 0.5)), value(rel(1) + 0.01 * (u(rng) - 0.5))};
      o.covariance << value(1e-4), value(0.0), value(0.0), value(1e-4);
      if (u(rng) < 0.5) o.colour = c.colour;
      r = f.update(o).outcome;
    }
    ++outcomes[static_cast<std::size_t>(r)];
    ASSERT_TRUE(f.state().allFinite()) << i;
    ASSERT_TRUE(f.covariance().allFinite()) << i;
    ASSERT_LE(std::abs(f.state()(2)), kPi) << i;
    if (r != loc::FilterOutcome::accepted) {
      ASSERT_EQ(f.state(), x0) << i;
      ASSERT_EQ(f.covariance(), p0) << i;
    }
    if (i % 1000 == 999) {
      ASSERT_EQ(f.reset(start_at({0.0, 0.0, 0.0}, 0.05, 0.1)), loc::FilterOutcome::accepted);
    }
  }
  EXPECT_GT(outcomes[static_cast<std::size_t>(loc::FilterOutcome::accepted)], 50000);
  EXPECT_GT(outcomes[static_cast<std::size_t>(loc::FilterOutcome::non_finite)], 1000);
  EXPECT_GT(outcomes[static_cast<std::size_t>(loc::FilterOutcome::bad_covariance)], 1000);
  EXPECT_GT(outcomes[static_cast<std::size_t>(loc::FilterOutcome::implausible)], 1000);
  EXPECT_GT(outcomes[static_cast<std::size_t>(loc::FilterOutcome::gated)], 1000);
}

struct RunStats {
  double nees_sum = 0.0;
  int nees_n = 0, nees_inside = 0;
  double err2_xy = 0.0, err2_theta = 0.0;
  int matched = 0, mismatched = 0, gated = 0, ambiguous = 0, observed = 0;
};

void add_nees(RunStats& s, const Eigen::Vector3d& x, const Eigen::Matrix3d& p, const hal::Pose2& truth) {
  const Eigen::Vector3d e(x(0) - truth.x_m, x(1) - truth.y_m, hal::wrap_angle(x(2) - truth.theta_rad));
  const double q = e.dot(p.llt().solve(e));
  s.nees_sum += q;
  ++s.nees_n;
  s.nees_inside += q <= loc::chi2_quantile(0.95, 3) ? 1 : 0;
  s.err2_xy += e(0) * e(0) + e(1) * e(1);
  s.err2_theta += e(2) * e(2);
}

struct NoisyRuns {
  RunStats paper, fusing;
  std::uint64_t allocations = 0;
  int lost_runs = 0;  // runs whose paper filter ended more than 10 cm off
};

// 20 runs of 30 s along a driven path, odometry at 50 Hz with the report's wheel slip, a
// camera frame every third step (as the report's simulation, 5.3) looking at one goal and
// then the other, 0.5 px of pixel noise, corners within max_range_m. A third of
// the observations know their corner, a third only their goal's colour, a third nothing:
// every one matched must be matched right. The paper's filter and FusingFilter (fed the same
// triangulation as range and bearing, with the corner's true identity) see the same data.
void run_noisy(const loc::BallBlasterEkfConfig& config, double max_range_m, NoisyRuns& out) {
  const auto cam = camera();
  const auto corners = loc::goal_corners(ballblaster_field());
  const double b = config.wheel_base_m, k_m = config.k_m();
  const double pixel_std = 0.5, height_std = 0.001;
  RunStats& paper = out.paper;
  RunStats& fusing = out.fusing;
  for (int run = 0; run < 20; ++run) {
    std::mt19937_64 rng(1000 + static_cast<std::uint64_t>(run));
    std::normal_distribution<double> normal(0.0, 1.0);
    hal::Pose2 truth{0.0, 0.0, kPi / 2};
    double turned = 0.0, turn_sign = -1.0;  // a figure of eight: 35 cm circles right of the centre, then left
    const double s0 = 0.03, t0 = 0.05;
    const hal::Pose2 guess{truth.x_m + s0 * normal(rng), truth.y_m + s0 * normal(rng),
                           truth.theta_rad + t0 * normal(rng)};
    loc::BallBlasterEkf f(config, corners);
    loc::FusingFilter ff;
    ASSERT_EQ(f.reset(start_at(guess, s0, t0)), loc::FilterOutcome::accepted);
    ASSERT_EQ(ff.reset(start_at(guess, s0, t0), hal::Timestamp{}), loc::FilterOutcome::accepted);
    const auto heap_before = touchline::testing::heap_allocations();
    for (int step = 0; step < 1500; ++step) {
      const double t = step * 0.02;
      const double v = 0.15, omega = turn_sign * v / 0.35;
      turned += std::abs(omega) * 0.02;
      if (turned >= 2 * kPi - 1e-9) {
        turned -= 2 * kPi;
        turn_sign = -turn_sign;
      }
      const double ds = v * 0.02, dth = omega * 0.02;
      const double r = ds + dth * b / 2, l = ds - dth * b / 2;
      const auto m = loc::midstep_motion(truth.theta_rad, ds, 0.0, dth);
      truth = {truth.x_m + m.step(0), truth.y_m + m.step(1), hal::wrap_angle(truth.theta_rad + dth)};
      // The encoders count what the wheels turned; the ground moved by that plus slip.
      const loc::WheelTravel measured{r + std::sqrt(k_m * std::abs(r)) * normal(rng),
                                      l + std::sqrt(k_m * std::abs(l)) * normal(rng)};
      ASSERT_EQ(f.predict(measured), loc::FilterOutcome::accepted);
      loc::OdometryIncrement inc;
      inc.stamp = hal::Timestamp::from_seconds(t + 0.02);
      inc.dx_m = (measured.right_m + measured.left_m) / 2;
      inc.dtheta_rad = (measured.right_m - measured.left_m) / b;
      const double vr = k_m * std::abs(measured.right_m), vl = k_m * std::abs(measured.left_m);
      inc.covariance = {(vr + vl) / 4, 0, (vr - vl) / (2 * b), 0, 0, 0, (vr - vl) / (2 * b), 0, (vr + vl) / (b * b)};
      ASSERT_EQ(ff.predict(inc), loc::FilterOutcome::accepted);
      if (step % 3 == 2) {
        const double goal_x = (step / 250) % 2 == 0 ? 0.915 : -0.915;
        const double pan = pan_to_goal(truth, goal_x), tilt = -0.05;
        for (std::size_t i = 0; i < 4; ++i) {
          auto px = render(cam, truth, pan, tilt, corners[i].position);
          if (!px) continue;
          (*px)[0] += pixel_std * normal(rng);
          (*px)[1] += pixel_std * normal(rng);
          auto o = loc::observe_corner(cam, *px, pan, tilt, pixel_std, height_std, inc.stamp);
          if (!o || o->position.norm() > max_range_m) continue;
          // A third know their corner, a third only its goal's colour, a third nothing.
          if (paper.observed % 3 != 2) o->colour = corners[i].colour;
          if (paper.observed % 3 == 0) o->side = corners[i].side;
          ++paper.observed;
          const auto u = f.update(*o);
          if (u.outcome == loc::FilterOutcome::gated) {
            ++(u.ambiguous ? paper.ambiguous : paper.gated);
          } else {
            ++(u.corner == i ? paper.matched : paper.mismatched);
          }
          const auto rb = loc::to_range_bearing(*o, corners[i].position);
          ASSERT_TRUE(rb);
          if (ff.update(*rb) == loc::FilterOutcome::gated) ++fusing.gated;
          ++fusing.observed;
        }
      }
      add_nees(paper, f.state(), f.covariance(), truth);
      add_nees(fusing, ff.state(), ff.covariance(), truth);
    }
    out.allocations += touchline::testing::heap_allocations() - heap_before;
    if (std::hypot(f.state()(0) - truth.x_m, f.state()(1) - truth.y_m) > 0.1) ++out.lost_runs;
  }
}

void print(const char* what, const RunStats& s) {
  std::printf(
      "%s: NEES mean %.3f, inside the 95%% bound %.3f, rms error %.2f mm %.3f deg, %d observations, %d "
      "gated, %d ambiguous, %d mismatched\n",
      what, s.nees_sum / s.nees_n, static_cast<double>(s.nees_inside) / s.nees_n, std::sqrt(s.err2_xy / s.nees_n) / kMm,
      std::sqrt(s.err2_theta / s.nees_n) * 180 / kPi, s.observed, s.gated, s.ambiguous, s.mismatched);
}

}  // namespace

// Consistency along a driven path, with corners within 1.2 m: the NEES of both filters
// near 3, and every observation matched to its corner.
TEST(BallBlasterEkf, NoisyRunsAreConsistentAndMatchTheRightCorner) {
  NoisyRuns r;
  run_noisy({}, 1.2, r);  // at 1.2 m, half a pixel is 2 cm of range
  ASSERT_FALSE(HasFatalFailure());
  EXPECT_EQ(r.allocations, 0u);
  print("paper EKF", r.paper);
  print("fusing filter", r.fusing);
  for (const auto* s : {&r.paper, &r.fusing}) {
    const double mean = s->nees_sum / s->nees_n, inside = static_cast<double>(s->nees_inside) / s->nees_n;
    EXPECT_GT(mean, 2.6);
    EXPECT_LT(mean, 3.4);
    EXPECT_GT(inside, 0.92);
    EXPECT_LT(inside, 0.98);
  }
  EXPECT_GT(r.paper.observed, 5000);
  EXPECT_EQ(r.paper.mismatched, 0);
  EXPECT_LT(r.paper.gated + r.paper.ambiguous, r.paper.observed / 200);
  EXPECT_EQ(r.lost_runs, 0);
}

// With corners up to 1.5 m, a goal's two corners are sometimes both plausible: the report's
// rule alone (the closest inside the gate) then guesses, matches wrong, and loses the pose;
// with the ambiguity margin those observations are discarded and every run keeps it.
TEST(BallBlasterEkf, TheAmbiguityMarginKeepsAGuessFromLosingThePose) {
  loc::BallBlasterEkfConfig report_rule;
  report_rule.ambiguity_margin_chi2 = 0.0;
  NoisyRuns guess, margin;
  run_noisy(report_rule, 1.5, guess);
  run_noisy({}, 1.5, margin);
  ASSERT_FALSE(HasFatalFailure());
  print("report's rule, 1.5 m", guess.paper);
  print("with the margin, 1.5 m", margin.paper);
  print("fusing filter, 1.5 m", margin.fusing);
  std::printf("runs lost: %d with the report's rule, %d with the margin\n", guess.lost_runs, margin.lost_runs);
  EXPECT_GT(guess.paper.mismatched, 10);
  EXPECT_GE(guess.lost_runs, 1);
  EXPECT_EQ(margin.paper.mismatched, 0);
  EXPECT_EQ(margin.lost_runs, 0);
  EXPECT_GT(margin.paper.ambiguous, 0);
  const double mean = margin.paper.nees_sum / margin.paper.nees_n;
  EXPECT_LT(mean, 3.6);
}
