#include "touchline/localization/odometry_steps.hpp"

#include <Eigen/Core>
#include <cmath>
#include <stdexcept>

namespace touchline::localization {

namespace {
using Mat3 = Eigen::Matrix3d;
using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

// R(phi) v, and its derivative with respect to phi.
Eigen::Vector2d rotate(double phi, double x, double y) {
  const double c = std::cos(phi), s = std::sin(phi);
  return {c * x - s * y, s * x + c * y};
}
Eigen::Vector2d rotate_derivative(double phi, double x, double y) {
  const Eigen::Vector2d r = rotate(phi, x, y);
  return {-r.y(), r.x()};
}
}  // namespace

// With the mid-step convention, a moves the body by R(alpha/2) a.d in the start frame
// and b by R(alpha + beta/2) b.d; the composition's own displacement c.d must satisfy
// R(Theta/2) c.d = their sum, Theta = alpha + beta, which gives
//   c.d = R(-beta/2) a.d + R(alpha/2) b.d.
// Its Jacobians with respect to (a.dx, a.dy, alpha) and (b.dx, b.dy, beta) carry each
// increment's covariance: C = Ja Qa Ja^T + Jb Qb Jb^T.
OdometryIncrement compose(const OdometryIncrement& a, const OdometryIncrement& b) {
  const double alpha = a.dtheta_rad, beta = b.dtheta_rad;
  const Eigen::Vector2d from_a = rotate(-beta / 2.0, a.dx_m, a.dy_m);
  const Eigen::Vector2d from_b = rotate(alpha / 2.0, b.dx_m, b.dy_m);
  Mat3 ja = Mat3::Zero(), jb = Mat3::Zero();
  const double ca = std::cos(-beta / 2.0), sa = std::sin(-beta / 2.0);
  const double cb = std::cos(alpha / 2.0), sb = std::sin(alpha / 2.0);
  ja.block<2, 2>(0, 0) << ca, -sa, sa, ca;
  ja.block<2, 1>(0, 2) = 0.5 * rotate_derivative(alpha / 2.0, b.dx_m, b.dy_m);
  ja(2, 2) = 1.0;
  jb.block<2, 2>(0, 0) << cb, -sb, sb, cb;
  jb.block<2, 1>(0, 2) = -0.5 * rotate_derivative(-beta / 2.0, a.dx_m, a.dy_m);
  jb(2, 2) = 1.0;
  const Eigen::Map<const RowMat3> qa(a.covariance.data()), qb(b.covariance.data());
  const Mat3 q = ja * qa * ja.transpose() + jb * qb * jb.transpose();

  OdometryIncrement c;
  c.stamp = b.stamp;
  c.dx_m = from_a.x() + from_b.x();
  c.dy_m = from_a.y() + from_b.y();
  c.dtheta_rad = alpha + beta;
  Eigen::Map<RowMat3>(c.covariance.data()) = 0.5 * (q + q.transpose());
  return c;
}

OdometrySteps::OdometrySteps(hal::Duration length) : length_(length) {
  if (length.count() <= 0) throw std::invalid_argument("odometry steps: the step length must be positive");
}

bool OdometrySteps::add(const OdometryIncrement& increment, const hal::Pose2& pose_after) {
  if (!started_) {
    started_ = true;
    last_stamp_ = increment.stamp;
    open_begin_ = increment.stamp;
    return false;
  }
  if (!(increment.stamp > last_stamp_)) {
    ++out_of_order_;
    return false;
  }
  last_stamp_ = increment.stamp;
  open_ = open_empty_ ? increment : compose(open_, increment);
  open_empty_ = false;
  if (increment.stamp - open_begin_ < length_) return false;
  OdometryStep& step = ring_[next_];
  step.sequence = ++closed_;
  step.begin = open_begin_;
  step.increment = open_;
  step.odometry_pose = pose_after;
  next_ = (next_ + 1) % kCapacity;
  if (size_ < kCapacity) ++size_;
  open_begin_ = increment.stamp;
  open_empty_ = true;
  return true;
}

std::optional<double> OdometrySteps::heading_at(hal::Timestamp t) const {
  if (size_ == 0) return std::nullopt;
  const OdometryStep& newest = (*this)[size_ - 1];
  if (t >= newest.increment.stamp) {
    if (t - newest.increment.stamp > length_) return std::nullopt;
    return newest.odometry_pose.theta_rad;
  }
  for (std::size_t i = size_ - 1; i > 0; --i) {
    const OdometryStep& before = (*this)[i - 1];
    if (t < before.increment.stamp) continue;
    const OdometryStep& after = (*this)[i];
    const double span = hal::to_seconds(after.increment.stamp - before.increment.stamp);
    const double f = span > 0.0 ? hal::to_seconds(t - before.increment.stamp) / span : 1.0;
    const double turn = hal::wrap_angle(after.odometry_pose.theta_rad - before.odometry_pose.theta_rad);
    return hal::wrap_angle(before.odometry_pose.theta_rad + f * turn);
  }
  return std::nullopt;  // older than the oldest end
}

}  // namespace touchline::localization
