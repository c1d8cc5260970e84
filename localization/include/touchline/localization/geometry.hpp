#pragma once
// Gaussians in the plane and in space, their uncertainty ellipses, chi-square quantiles
// and circular means: the geometry every localization method shares.
//
// Everything here works on fixed-size Eigen matrices and allocates nothing, so it can run
// on every executive tick.

#include <Eigen/Core>
#include <optional>
#include <span>

namespace touchline::localization {

struct Gaussian2 {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
};

struct Gaussian3 {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
};

// The chi-square distribution with `dof` degrees of freedom (1 or more): its cumulative
// distribution at x, and the x below which a share p (0 < p < 1) of it lies. Both are
// computed from the regularized incomplete gamma function, to about 1e-12. Out-of-range
// arguments give NaN.
double chi2_cdf(double x, int dof);
double chi2_quantile(double p, int dof);

// Is `cov` a covariance: finite, symmetric (to 1e-9 of its largest entry) and positive
// semi-definite (no eigenvalue below -1e-12 of its largest)?
bool is_covariance(const Eigen::Matrix2d& cov);
bool is_covariance(const Eigen::Matrix3d& cov);

// (x - mean)^T cov^-1 (x - mean); NaN when cov is singular or not a covariance.
double mahalanobis_squared(const Gaussian2& g, const Eigen::Vector2d& x);
double mahalanobis_squared(const Gaussian3& g, const Eigen::Vector3d& x);

// The ellipse that holds a share `confidence` of a 2-D Gaussian: points x with
// (x - mean)^T cov^-1 (x - mean) <= chi2_quantile(confidence, 2).
struct Ellipse2 {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double semi_major = 0.0;
  double semi_minor = 0.0;
  double angle_rad = 0.0;  // of the major axis from +x, in (-pi/2, pi/2]
};
// nullopt when cov is not a covariance or confidence is not in (0, 1).
std::optional<Ellipse2> ellipse(const Gaussian2& g, double confidence);

// The same for a 3-D Gaussian: semi-axes in decreasing order, and their unit directions
// as the columns of `axes` (a rotation: right-handed).
struct Ellipsoid3 {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d semi_axes = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
};
std::optional<Ellipsoid3> ellipsoid(const Gaussian3& g, double confidence);

// The marginal of two of a 3-D Gaussian's coordinates (default x, y of a pose).
Gaussian2 marginal(const Gaussian3& g, int first = 0, int second = 1);

// The circular mean of angles (radians), optionally weighted (weights non-negative, as
// many as the angles, or empty for equal weights): atan2 of the summed sines and cosines.
// `resultant` is the mean resultant length, in [0, 1]: 1 when all agree, near 0 when they
// spread around the circle. nullopt when there is no angle or the resultant is below
// 1e-9 (opposite angles have no mean).
struct CircularMean {
  double mean_rad = 0.0;    // in (-pi, pi]
  double resultant = 0.0;
};
std::optional<CircularMean> circular_mean(std::span<const double> angles, std::span<const double> weights = {});

}  // namespace touchline::localization
