#pragma once
// The mid-step motion model of the Ball Blaster report (paper 004, section 5.1) and its
// two Jacobians, shared by everything that dead-reckons or predicts with it
// (WheelOdometry, the fusing filter, the Ball Blaster EKF).
//
// A body displacement (dx, dy, dtheta) in the robot's frame at the step's start is applied
// along the mid-step heading theta + dtheta/2:
//   p' = p + ( dx cos(h) - dy sin(h),  dx sin(h) + dy cos(h),  dtheta ),  h = theta + dtheta/2
// For a differential drive dy = 0 and dx = ds, which is the report's f(x, y, theta, ds_r, ds_l)
// (the extracted text prints the increment alone as p'; the "p +" is lost, as the text
// after it, "update its pose", and the drift argument that follows make clear).
// Fp = dp'/dp, and Fb = dp'/d(dx, dy, dtheta): the heading moves by half of dtheta, which
// gives the third column's step/2 terms. The report's Jacobian with respect to the wheel
// travels is Fb A, with A the map from wheel travel to (dx, dy, dtheta).

#include <Eigen/Core>
#include <cmath>

namespace touchline::localization {

struct MidStepMotion {
  Eigen::Vector3d step;  // added to (x, y, theta); theta to be wrapped by the caller
  Eigen::Matrix3d fp;    // d p' / d (x, y, theta)
  Eigen::Matrix3d fb;    // d p' / d (dx, dy, dtheta)
};

inline MidStepMotion midstep_motion(double theta_rad, double dx_m, double dy_m, double dtheta_rad) {
  const double heading = theta_rad + dtheta_rad / 2.0;
  const double c = std::cos(heading);
  const double s = std::sin(heading);
  MidStepMotion m;
  m.step << dx_m * c - dy_m * s, dx_m * s + dy_m * c, dtheta_rad;
  m.fp.setIdentity();
  m.fp(0, 2) = -m.step(1);
  m.fp(1, 2) = m.step(0);
  m.fb << c, -s, -m.step(1) / 2.0,  //
      s, c, m.step(0) / 2.0,        //
      0.0, 0.0, 1.0;
  return m;
}

}  // namespace touchline::localization
