#pragma once
// Dead reckoning from wheel encoders, with the error propagation of the Ball Blaster
// report (paper 004, section 5.1), for a differential drive and for an omni base.
//
// For a differential drive the report's equations are
//   p' = p + ( ds cos(theta + dtheta/2), ds sin(theta + dtheta/2), dtheta )
//   ds = (ds_r + ds_l) / 2,   dtheta = (ds_r - ds_l) / b
//   Sigma_delta = diag(k |ds_r|, k |ds_l|)
//   Sigma_p' = Fp Sigma_p Fp^T + Fd Sigma_delta Fd^T
// with Fp, Fd the Jacobians of p' with respect to the pose and to the wheel travels
// (midstep_motion.hpp, shared with the Ball Blaster EKF).
// touchline writes the body's displacement as a linear map of the wheel travels,
// (dx, dy, dtheta) = A (ds_1 .. ds_n) (hal/kinematics.hpp), applies it along the mid-step
// heading, and propagates the same per-wheel variance k |ds_i| through the same two
// Jacobians. For a differential drive (dy = 0) this is exactly the report's model; for an
// omni base it is its natural extension, with the least-squares A of four wheels.
//
// The report chose k = 0.05 without saying its units. Read in metres, a wheel's travel
// would have a standard deviation of 22 cm after one metre, which no robot has; read in
// centimetres (the scale of its 18 cm robot), it is k = 0.0005 m, a 2 cm standard
// deviation per metre. touchline works in metres, so its default is 0.0005.

#include "touchline/hal/kinematics.hpp"
#include "touchline/hal/wheel_drive.hpp"
#include "touchline/localization/odometry_increment.hpp"
#include "touchline/localization/pose_estimate.hpp"

namespace touchline::localization {

struct WheelOdometryConfig {
  hal::WheelGeometry wheels;  // base, wheels, radius, counts per revolution
  double k = 0.0005;          // paper 004, section 5.1, in metres (see above)
};

class WheelOdometry {
 public:
  // Throws std::invalid_argument for impossible geometry (the kinematics' reason) or a
  // negative k.
  explicit WheelOdometry(const WheelOdometryConfig& config);

  // Starts dead reckoning from `pose` with its covariance; the next update only latches
  // the encoder counts.
  void reset(const PoseEstimate& start);
  // Integrates the wheel travel since the previous sample.
  void update(const hal::EncoderSample& sample);

  const PoseEstimate& estimate() const { return estimate_; }
  // The last update's step in the robot's frame with its covariance A Sigma_delta A^T
  // (A: wheel travel to body motion), stamped with the sample's time: what the fusing
  // filter predicts from. Predicting with it through the same mid-step model gives
  // exactly estimate(). Zero motion before the second sample.
  const OdometryIncrement& last_increment() const { return increment_; }
  // Distance travelled by the robot's centre since reset, in metres.
  double distance_m() const { return distance_m_; }

 private:
  WheelOdometryConfig config_;
  hal::WheelKinematics kinematics_;
  double metres_per_count_;
  PoseEstimate estimate_;
  OdometryIncrement increment_;
  hal::EncoderSample last_;
  bool have_last_ = false;
  double distance_m_ = 0.0;
};

}  // namespace touchline::localization
