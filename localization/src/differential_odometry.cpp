#include "touchline/localization/differential_odometry.hpp"

#include <Eigen/Core>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace touchline::localization {

DifferentialOdometry::DifferentialOdometry(const DifferentialOdometryConfig& config) : config_(config) {
  if (!(config.wheel_radius_m > 0.0) || !(config.wheel_base_m > 0.0) || !(config.counts_per_revolution > 0.0)) {
    throw std::invalid_argument("odometry: wheel radius, wheel base and counts per revolution must be positive");
  }
  if (!(config.k >= 0.0)) throw std::invalid_argument("odometry: the error parameter k must be non-negative");
  metres_per_count_ = 2.0 * std::numbers::pi * config.wheel_radius_m / config.counts_per_revolution;
}

void DifferentialOdometry::reset(const PoseEstimate& start) {
  estimate_ = start;
  have_last_ = false;
  distance_m_ = 0.0;
}

void DifferentialOdometry::update(const hal::EncoderSample& sample) {
  if (!have_last_) {
    last_ = sample;
    have_last_ = true;
    return;
  }
  const double ds_l = static_cast<double>(sample.counts[0] - last_.counts[0]) * metres_per_count_;
  const double ds_r = static_cast<double>(sample.counts[1] - last_.counts[1]) * metres_per_count_;
  last_ = sample;

  const double b = config_.wheel_base_m;
  const double ds = (ds_r + ds_l) / 2.0;
  const double dtheta = (ds_r - ds_l) / b;
  const double heading = estimate_.pose.theta_rad + dtheta / 2.0;
  const double c = std::cos(heading);
  const double s = std::sin(heading);

  // Jacobian with respect to the pose (x, y, theta).
  Eigen::Matrix3d fp = Eigen::Matrix3d::Identity();
  fp(0, 2) = -ds * s;
  fp(1, 2) = ds * c;
  // Jacobian with respect to (ds_r, ds_l).
  Eigen::Matrix<double, 3, 2> fd;
  fd(0, 0) = 0.5 * c - ds / (2.0 * b) * s;
  fd(0, 1) = 0.5 * c + ds / (2.0 * b) * s;
  fd(1, 0) = 0.5 * s + ds / (2.0 * b) * c;
  fd(1, 1) = 0.5 * s - ds / (2.0 * b) * c;
  fd(2, 0) = 1.0 / b;
  fd(2, 1) = -1.0 / b;
  const Eigen::Matrix2d sigma_delta = Eigen::Vector2d(config_.k * std::abs(ds_r), config_.k * std::abs(ds_l)).asDiagonal();

  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> sigma(estimate_.covariance.data());
  const Eigen::Matrix3d propagated = fp * sigma * fp.transpose() + fd * sigma_delta * fd.transpose();
  sigma = 0.5 * (propagated + propagated.transpose());  // keep it exactly symmetric

  estimate_.pose.x_m += ds * c;
  estimate_.pose.y_m += ds * s;
  estimate_.pose.theta_rad = hal::wrap_angle(estimate_.pose.theta_rad + dtheta);
  distance_m_ += std::abs(ds);
}

}  // namespace touchline::localization
