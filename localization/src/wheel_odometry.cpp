#include "touchline/localization/wheel_odometry.hpp"

#include <Eigen/Core>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "touchline/localization/midstep_motion.hpp"

namespace touchline::localization {

WheelOdometry::WheelOdometry(const WheelOdometryConfig& config)
    : config_(config), kinematics_(hal::WheelKinematics::checked(config.wheels, "odometry")) {
  if (!(config.wheels.counts_per_revolution > 0.0)) {
    throw std::invalid_argument("odometry: counts per revolution must be positive");
  }
  if (!(config.k >= 0.0)) throw std::invalid_argument("odometry: the error parameter k must be non-negative");
  metres_per_count_ = 2.0 * std::numbers::pi * config.wheels.wheel_radius_m / config.wheels.counts_per_revolution;
}

void WheelOdometry::reset(const PoseEstimate& start) {
  estimate_ = start;
  increment_ = {};
  have_last_ = false;
  distance_m_ = 0.0;
}

void WheelOdometry::update(const hal::EncoderSample& sample) {
  if (!have_last_) {
    last_ = sample;
    have_last_ = true;
    increment_ = {};
    increment_.stamp = sample.stamp;
    return;
  }
  const std::size_t n = kinematics_.wheel_count();
  std::array<double, hal::kMaxWheels> ds{};
  for (std::size_t i = 0; i < n; ++i) {
    ds[i] = static_cast<double>(sample.counts[i] - last_.counts[i]) * metres_per_count_;
  }
  last_ = sample;

  const hal::BodyDelta d = kinematics_.displacement(ds);
  const auto& a = kinematics_.travel_to_body();
  // The step along the mid-step heading with Fp (Jacobian with respect to the pose) and
  // Fb (with respect to the body's displacement); Fd = Fb A is the Jacobian with respect
  // to each wheel's travel.
  const MidStepMotion m = midstep_motion(estimate_.pose.theta_rad, d.dx_m, d.dy_m, d.dtheta_rad);
  const Eigen::Matrix3d& fp = m.fp;
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, hal::kMaxWheels> fd(3, static_cast<Eigen::Index>(n));
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, hal::kMaxWheels, 1> sigma_delta(static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) {
    const auto col = static_cast<Eigen::Index>(i);
    fd.col(col) = m.fb * Eigen::Vector3d(a[0][i], a[1][i], a[2][i]);
    sigma_delta(col) = config_.k * std::abs(ds[i]);
  }

  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> sigma(estimate_.covariance.data());
  const Eigen::Matrix3d propagated =
      fp * sigma * fp.transpose() + fd * sigma_delta.asDiagonal() * fd.transpose();
  sigma = 0.5 * (propagated + propagated.transpose());  // keep it exactly symmetric

  // The same step in the robot's frame, for the fusing filter: covariance A Sigma_delta A^T.
  increment_.stamp = sample.stamp;
  increment_.dx_m = d.dx_m;
  increment_.dy_m = d.dy_m;
  increment_.dtheta_rad = d.dtheta_rad;
  for (std::size_t r = 0; r < 3; ++r) {
    for (std::size_t col = 0; col < 3; ++col) {
      double q = 0.0;
      for (std::size_t i = 0; i < n; ++i) q += a[r][i] * sigma_delta(static_cast<Eigen::Index>(i)) * a[col][i];
      increment_.covariance[r * 3 + col] = q;
    }
  }

  estimate_.pose.x_m += m.step(0);
  estimate_.pose.y_m += m.step(1);
  estimate_.pose.theta_rad = hal::wrap_angle(estimate_.pose.theta_rad + d.dtheta_rad);
  distance_m_ += std::hypot(d.dx_m, d.dy_m);
}

}  // namespace touchline::localization
