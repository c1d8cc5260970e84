// Gaussians, their ellipses, chi-square quantiles, circular means and the pose fix type.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <numbers>
#include <random>

#include "heap_counter.hpp"
#include "touchline/localization/geometry.hpp"
#include "touchline/localization/pose_fix.hpp"

namespace hal = touchline::hal;
namespace loc = touchline::localization;

namespace {
Eigen::Matrix2d rotated(double major_var, double minor_var, double angle) {
  const Eigen::Matrix2d r = Eigen::Rotation2Dd(angle).toRotationMatrix();
  return r * Eigen::Vector2d(major_var, minor_var).asDiagonal() * r.transpose();
}
}  // namespace

TEST(Chi2, QuantilesMatchTables) {
  // Reference values: the chi-square table (to the digits printed there).
  EXPECT_NEAR(loc::chi2_quantile(0.95, 1), 3.841458820694124, 1e-9);
  EXPECT_NEAR(loc::chi2_quantile(0.95, 2), 5.991464547107979, 1e-9);
  EXPECT_NEAR(loc::chi2_quantile(0.95, 3), 7.814727903251178, 1e-9);
  EXPECT_NEAR(loc::chi2_quantile(0.99, 3), 11.344866730144373, 1e-9);
  EXPECT_NEAR(loc::chi2_quantile(0.05, 10), 3.940299136119250, 1e-8);
  EXPECT_NEAR(loc::chi2_quantile(0.975, 100), 129.56119718117, 1e-7);
  EXPECT_NEAR(loc::chi2_quantile(0.025, 100), 74.221927474405, 1e-7);
  EXPECT_NEAR(loc::chi2_quantile(0.5, 1), 0.454936423119573, 1e-9);
}

TEST(Chi2, ClosedFormsAndRoundTrip) {
  for (double p : {0.01, 0.3, 0.5, 0.9, 0.95, 0.999}) {
    EXPECT_NEAR(loc::chi2_quantile(p, 2), -2.0 * std::log(1.0 - p), 1e-10) << p;  // 2 dof: exponential
    for (int dof : {1, 2, 3, 7, 30, 1500}) {
      EXPECT_NEAR(loc::chi2_cdf(loc::chi2_quantile(p, dof), dof), p, 1e-11) << p << " " << dof;
    }
  }
  for (double x : {0.01, 0.5, 1.0, 3.0, 10.0}) {
    EXPECT_NEAR(loc::chi2_cdf(x, 1), std::erf(std::sqrt(x / 2.0)), 1e-13) << x;
    // 3 dof: erf(sqrt(x/2)) - sqrt(2x/pi) exp(-x/2).
    EXPECT_NEAR(loc::chi2_cdf(x, 3), std::erf(std::sqrt(x / 2.0)) - std::sqrt(2.0 * x / std::numbers::pi) * std::exp(-x / 2.0),
                1e-13)
        << x;
  }
  EXPECT_EQ(loc::chi2_cdf(0.0, 3), 0.0);
  EXPECT_EQ(loc::chi2_cdf(INFINITY, 3), 1.0);
  EXPECT_TRUE(std::isnan(loc::chi2_quantile(0.0, 3)));
  EXPECT_TRUE(std::isnan(loc::chi2_quantile(1.0, 3)));
  EXPECT_TRUE(std::isnan(loc::chi2_quantile(0.5, 0)));
  EXPECT_TRUE(std::isnan(loc::chi2_cdf(NAN, 2)));
}

TEST(Ellipse, AxesAndAngleOfARotatedCovariance) {
  const double q = loc::chi2_quantile(0.95, 2);
  for (double angle : {0.0, 0.3, std::numbers::pi / 2.0, -1.2, 1.5}) {
    loc::Gaussian2 g;
    g.mean << 1.0, -2.0;
    g.cov = rotated(4.0, 0.25, angle);
    const auto e = loc::ellipse(g, 0.95);
    ASSERT_TRUE(e);
    EXPECT_NEAR(e->semi_major, 2.0 * std::sqrt(q), 1e-12);
    EXPECT_NEAR(e->semi_minor, 0.5 * std::sqrt(q), 1e-12);
    // The major axis is only defined up to a half turn.
    EXPECT_NEAR(std::sin(e->angle_rad - angle), 0.0, 1e-12) << angle;
    EXPECT_GT(e->angle_rad, -std::numbers::pi / 2.0);
    EXPECT_LE(e->angle_rad, std::numbers::pi / 2.0);
    EXPECT_EQ(e->center, g.mean);
  }
  loc::Gaussian2 round;
  round.cov = Eigen::Matrix2d::Identity() * 0.01;
  const auto c = loc::ellipse(round, 0.5);
  ASSERT_TRUE(c);
  EXPECT_NEAR(c->semi_major, c->semi_minor, 1e-15);
  EXPECT_EQ(c->angle_rad, 0.0);
}

TEST(Ellipse, HoldsItsShareOfSamples) {
  // Draw from the Gaussian and count how many land inside its 90% ellipse.
  loc::Gaussian2 g;
  g.mean << 0.5, 0.2;
  g.cov = rotated(0.09, 0.01, 0.7);
  const auto e = loc::ellipse(g, 0.9);
  ASSERT_TRUE(e);
  const Eigen::Matrix2d root = g.cov.llt().matrixL();
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01;
  const int n = 20000;
  int inside = 0;
  const Eigen::Rotation2Dd to_axes(-e->angle_rad);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d x = g.mean + root * Eigen::Vector2d(n01(rng), n01(rng));
    const Eigen::Vector2d u = to_axes * (x - e->center);
    if (std::pow(u.x() / e->semi_major, 2) + std::pow(u.y() / e->semi_minor, 2) <= 1.0) ++inside;
  }
  // Binomial(20000, 0.9): standard deviation 42; allow 4 of them.
  EXPECT_NEAR(inside, 0.9 * n, 4.0 * std::sqrt(n * 0.9 * 0.1));
}

TEST(Ellipse, RefusesWhatIsNotACovariance) {
  loc::Gaussian2 g;
  g.cov << 1.0, 2.0, 2.0, 1.0;  // eigenvalues 3 and -1
  EXPECT_FALSE(loc::ellipse(g, 0.95));
  g.cov << 1.0, 0.5, 0.0, 1.0;  // not symmetric
  EXPECT_FALSE(loc::ellipse(g, 0.95));
  g.cov << NAN, 0.0, 0.0, 1.0;
  EXPECT_FALSE(loc::ellipse(g, 0.95));
  g.cov = Eigen::Matrix2d::Identity();
  EXPECT_FALSE(loc::ellipse(g, 0.0));
  EXPECT_FALSE(loc::ellipse(g, 1.0));
  g.mean << INFINITY, 0.0;
  EXPECT_FALSE(loc::ellipse(g, 0.5));
  // A degenerate (singular) covariance is a covariance: a flat ellipse.
  loc::Gaussian2 flat;
  flat.cov << 1.0, 0.0, 0.0, 0.0;
  const auto e = loc::ellipse(flat, 0.95);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->semi_minor, 0.0);
}

TEST(Ellipsoid, AxesRebuildTheCovariance) {
  const Eigen::Matrix3d r =
      (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-0.9, Eigen::Vector3d(1, 1, 0).normalized()))
          .toRotationMatrix();
  loc::Gaussian3 g;
  g.mean << 1.0, 2.0, 3.0;
  g.cov = r * Eigen::Vector3d(0.5, 4.0, 0.01).asDiagonal() * r.transpose();
  const auto e = loc::ellipsoid(g, 0.99);
  ASSERT_TRUE(e);
  const double q = loc::chi2_quantile(0.99, 3);
  EXPECT_NEAR(e->semi_axes(0), std::sqrt(4.0 * q), 1e-10);
  EXPECT_NEAR(e->semi_axes(1), std::sqrt(0.5 * q), 1e-10);
  EXPECT_NEAR(e->semi_axes(2), std::sqrt(0.01 * q), 1e-10);
  EXPECT_NEAR(e->axes.determinant(), 1.0, 1e-12);
  const Eigen::Matrix3d rebuilt = e->axes * (e->semi_axes.array().square() / q).matrix().asDiagonal() * e->axes.transpose();
  EXPECT_LT((rebuilt - g.cov).cwiseAbs().maxCoeff(), 1e-12);
  g.cov(0, 1) = 7.0;  // no longer symmetric
  EXPECT_FALSE(loc::ellipsoid(g, 0.99));
}

TEST(Gaussian, MahalanobisAndMarginal) {
  loc::Gaussian3 g;
  g.mean << 1.0, 1.0, 0.0;
  g.cov = Eigen::Vector3d(4.0, 1.0, 0.25).asDiagonal();
  EXPECT_NEAR(loc::mahalanobis_squared(g, Eigen::Vector3d(3.0, 2.0, 0.5)), 1.0 + 1.0 + 1.0, 1e-12);
  const auto m = loc::marginal(g);
  EXPECT_EQ(m.mean, Eigen::Vector2d(1.0, 1.0));
  EXPECT_NEAR(loc::mahalanobis_squared(m, Eigen::Vector2d(1.0, 3.0)), 4.0, 1e-12);
  const auto yt = loc::marginal(g, 1, 2);
  EXPECT_EQ(yt.cov(1, 1), 0.25);
  g.cov(2, 2) = 0.0;  // singular: no distance
  EXPECT_TRUE(std::isnan(loc::mahalanobis_squared(g, Eigen::Vector3d::Zero())));
}

TEST(CircularMean, AcrossTheWrap) {
  const double d = std::numbers::pi / 180.0;
  const std::array<double, 2> near_pi{179.0 * d, -179.0 * d};
  auto m = loc::circular_mean(near_pi);
  ASSERT_TRUE(m);
  EXPECT_NEAR(m->mean_rad, std::numbers::pi, 1e-12);  // (-pi, pi]: pi itself
  EXPECT_NEAR(m->resultant, std::cos(1.0 * d), 1e-12);
  const std::array<double, 2> near_zero{10.0 * d, 350.0 * d};
  m = loc::circular_mean(near_zero);
  ASSERT_TRUE(m);
  EXPECT_NEAR(m->mean_rad, 0.0, 1e-12);
  const std::array<double, 3> three{0.0, 90.0 * d, 180.0 * d};
  const std::array<double, 3> weights{1.0, 2.0, 1.0};
  m = loc::circular_mean(three, weights);
  ASSERT_TRUE(m);
  EXPECT_NEAR(m->mean_rad, 90.0 * d, 1e-12);
  EXPECT_NEAR(m->resultant, 0.5, 1e-12);
  const std::array<double, 2> opposite{0.3, 0.3 + std::numbers::pi};
  EXPECT_FALSE(loc::circular_mean(opposite));
  EXPECT_FALSE(loc::circular_mean({}));
  const std::array<double, 1> one_weight{1.0};
  EXPECT_FALSE(loc::circular_mean(three, one_weight));
  const std::array<double, 3> negative{1.0, -1.0, 1.0};
  EXPECT_FALSE(loc::circular_mean(three, negative));
}

TEST(PoseFix, NeesWrapsTheHeading) {
  loc::PoseEstimate e;
  e.pose = {1.0, 2.0, std::numbers::pi - 0.01};
  loc::set_covariance(e, Eigen::Vector3d(0.01, 0.04, 0.0001).asDiagonal());
  const hal::Pose2 truth{1.1, 1.8, -std::numbers::pi + 0.01};
  // Errors 0.1/0.1, 0.2/0.2 and -0.02/0.01 standard deviations: 1 + 1 + 4.
  EXPECT_NEAR(loc::pose_nees(e, truth), 6.0, 1e-9);
  EXPECT_NEAR(loc::position_nees(e, truth), 2.0, 1e-9);
  EXPECT_EQ(loc::covariance_matrix(e)(1, 1), 0.04);
  e.covariance = {};
  EXPECT_TRUE(std::isnan(loc::pose_nees(e, truth)));
}

TEST(PoseFix, EveryStatusAndMethodHasWords) {
  for (int s = 0; s <= static_cast<int>(loc::FixStatus::ill_conditioned); ++s) {
    EXPECT_NE(loc::describe(static_cast<loc::FixStatus>(s)), "unknown status") << s;
  }
  for (int m = 0; m <= static_cast<int>(loc::FixMethod::sanbot); ++m) {
    EXPECT_NE(loc::name(static_cast<loc::FixMethod>(m)), "unknown") << m;
  }
  const auto f = loc::invalid_fix(loc::FixMethod::sanbot, loc::FixStatus::bad_measurement, hal::Timestamp::from_ns(5), 300);
  EXPECT_FALSE(f.valid());
  EXPECT_EQ(f.landmarks, 255);
  EXPECT_EQ(f.stamp.ns, 5);
  static_assert(std::is_trivially_copyable_v<loc::PoseFix>);
}

TEST(Geometry, AllocatesNothing) {
  loc::Gaussian3 g;
  g.cov = Eigen::Vector3d(0.5, 4.0, 0.01).asDiagonal();
  const std::array<double, 3> angles{0.1, 0.2, 0.3};
  const auto before = touchline::testing::heap_allocations();
  double sink = 0.0;
  for (int i = 0; i < 10; ++i) {
    sink += loc::chi2_quantile(0.95, 3 + i);
    sink += loc::ellipsoid(g, 0.9)->semi_axes(0);
    sink += loc::ellipse(loc::marginal(g), 0.9)->semi_major;
    sink += loc::circular_mean(angles)->mean_rad;
    sink += loc::mahalanobis_squared(g, Eigen::Vector3d::Ones());
  }
  EXPECT_EQ(touchline::testing::heap_allocations(), before);
  EXPECT_TRUE(std::isfinite(sink));
}
