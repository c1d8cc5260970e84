#include "touchline/localization/geometry.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace touchline::localization {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The regularized lower incomplete gamma function P(a, x) for a > 0, x >= 0: by its power
// series below x = a + 1, where it converges fast, and above by the continued fraction of
// its complement Q = 1 - P (evaluated by Lentz's method).
double gamma_p(double a, double x) {
  if (x <= 0.0) return 0.0;
  const double log_prefix = -x + a * std::log(x) - std::lgamma(a);
  constexpr double kEps = 1e-15;
  if (x < a + 1.0) {
    double term = 1.0 / a;
    double sum = term;
    for (int n = 1; n < 10000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::abs(term) < std::abs(sum) * kEps) break;
    }
    return std::min(1.0, sum * std::exp(log_prefix));
  }
  constexpr double kTiny = 1e-300;
  double b = x + 1.0 - a;
  double c = 1.0 / kTiny;
  double d = 1.0 / b;
  double h = d;
  for (int i = 1; i < 10000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double step = d * c;
    h *= step;
    if (std::abs(step - 1.0) < kEps) break;
  }
  return std::max(0.0, 1.0 - std::exp(log_prefix) * h);
}

template <int N>
bool is_covariance_n(const Eigen::Matrix<double, N, N>& cov) {
  if (!cov.allFinite()) return false;
  const double largest = cov.cwiseAbs().maxCoeff();
  if (largest == 0.0) return true;
  if ((cov - cov.transpose()).cwiseAbs().maxCoeff() > 1e-9 * largest) return false;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> eig(cov, Eigen::EigenvaluesOnly);
  return eig.eigenvalues().minCoeff() >= -1e-12 * largest;
}

template <int N>
double mahalanobis_n(const Eigen::Matrix<double, N, 1>& mean, const Eigen::Matrix<double, N, N>& cov,
                     const Eigen::Matrix<double, N, 1>& x) {
  if (!is_covariance_n<N>(cov) || !x.allFinite()) return kNaN;
  Eigen::Matrix<double, N, N> inverse;
  bool invertible = false;
  cov.computeInverseWithCheck(inverse, invertible, 0.0);
  if (!invertible || !inverse.allFinite()) return kNaN;
  const Eigen::Matrix<double, N, 1> e = x - mean;
  return e.dot(inverse * e);
}
}  // namespace

double chi2_cdf(double x, int dof) {
  if (dof < 1 || std::isnan(x)) return kNaN;
  if (x <= 0.0) return 0.0;
  if (std::isinf(x)) return 1.0;
  return gamma_p(0.5 * dof, 0.5 * x);
}

double chi2_quantile(double p, int dof) {
  if (dof < 1 || !(p > 0.0 && p < 1.0)) return kNaN;
  // The CDF is increasing: bracket the answer, then bisect to the last bit.
  double lo = 0.0;
  double hi = std::max(1.0, static_cast<double>(dof));
  while (chi2_cdf(hi, dof) < p) {
    lo = hi;
    hi *= 2.0;
  }
  for (int i = 0; i < 200 && hi - lo > 1e-14 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (chi2_cdf(mid, dof) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

bool is_covariance(const Eigen::Matrix2d& cov) { return is_covariance_n<2>(cov); }
bool is_covariance(const Eigen::Matrix3d& cov) { return is_covariance_n<3>(cov); }

double mahalanobis_squared(const Gaussian2& g, const Eigen::Vector2d& x) { return mahalanobis_n<2>(g.mean, g.cov, x); }
double mahalanobis_squared(const Gaussian3& g, const Eigen::Vector3d& x) { return mahalanobis_n<3>(g.mean, g.cov, x); }

std::optional<Ellipse2> ellipse(const Gaussian2& g, double confidence) {
  if (!is_covariance(g.cov) || !g.mean.allFinite() || !(confidence > 0.0 && confidence < 1.0)) return std::nullopt;
  // Eigenvalues of the symmetric [a b; b c] in closed form; the major axis at half the
  // angle of (a - c, 2b).
  const double a = g.cov(0, 0);
  const double b = 0.5 * (g.cov(0, 1) + g.cov(1, 0));
  const double c = g.cov(1, 1);
  const double mid = 0.5 * (a + c);
  const double radius = std::hypot(0.5 * (a - c), b);
  const double scale = chi2_quantile(confidence, 2);  // = -2 ln(1 - confidence)
  Ellipse2 e;
  e.center = g.mean;
  e.semi_major = std::sqrt(scale * std::max(0.0, mid + radius));
  e.semi_minor = std::sqrt(scale * std::max(0.0, mid - radius));
  e.angle_rad = radius > 0.0 ? 0.5 * std::atan2(2.0 * b, a - c) : 0.0;
  return e;
}

std::optional<Ellipsoid3> ellipsoid(const Gaussian3& g, double confidence) {
  if (!is_covariance(g.cov) || !g.mean.allFinite() || !(confidence > 0.0 && confidence < 1.0)) return std::nullopt;
  const Eigen::Matrix3d symmetric = 0.5 * (g.cov + g.cov.transpose());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(symmetric);
  const double scale = chi2_quantile(confidence, 3);
  Ellipsoid3 e;
  e.center = g.mean;
  for (int i = 0; i < 3; ++i) {  // the solver sorts increasing; report decreasing
    e.semi_axes(i) = std::sqrt(scale * std::max(0.0, eig.eigenvalues()(2 - i)));
    e.axes.col(i) = eig.eigenvectors().col(2 - i);
  }
  if (e.axes.determinant() < 0.0) e.axes.col(2) = -e.axes.col(2);
  return e;
}

Gaussian2 marginal(const Gaussian3& g, int first, int second) {
  Gaussian2 m;
  m.mean << g.mean(first), g.mean(second);
  m.cov << g.cov(first, first), g.cov(first, second), g.cov(second, first), g.cov(second, second);
  return m;
}

std::optional<CircularMean> circular_mean(std::span<const double> angles, std::span<const double> weights) {
  if (angles.empty() || (!weights.empty() && weights.size() != angles.size())) return std::nullopt;
  double s = 0.0, c = 0.0, total = 0.0;
  for (std::size_t i = 0; i < angles.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (!(w >= 0.0) || !std::isfinite(w) || !std::isfinite(angles[i])) return std::nullopt;
    s += w * std::sin(angles[i]);
    c += w * std::cos(angles[i]);
    total += w;
  }
  if (!(total > 0.0)) return std::nullopt;
  const double resultant = std::hypot(s, c) / total;
  if (resultant < 1e-9) return std::nullopt;
  double mean = std::atan2(s, c);
  if (mean <= -std::numbers::pi) mean += 2.0 * std::numbers::pi;
  return CircularMean{mean, std::min(1.0, resultant)};
}

}  // namespace touchline::localization
