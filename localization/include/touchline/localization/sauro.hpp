#pragma once
// SAURO self-location (paper 002, Stella, Cicirelli, Distante): a compass gives the
// heading, the camera the visual angles to landmarks at known positions, and the camera's
// position is where the sight lines meet.
//
// Section 2, eqs (1)-(3): with the heading alpha known and a landmark L_i seen at the
// visual angle beta_i, the camera lies on the line through L_i with direction
// alpha + beta_i; two such lines meet at the camera. The paper writes each line as
// z = m x + p with m = tan(alpha + beta_i) (eq. 2 prints "atan", an extraction garble: the
// slope of a line at angle phi is tan phi), which cannot hold a line along the z axis;
// here each line is P = L_i - t_i u_i with the unit direction u_i, the same line without
// that singularity, and t_i > 0 is the range (the landmark must be ahead along its
// bearing, not behind).
// Section 3: three landmarks give three pairwise fixes A, B, C; the rectangle DEFG with
// sides parallel to the world axes around them, and the ellipse circumscribed to it, whose
// centre is the estimate and whose semi-axes are the standard deviations in x and y.
// Beyond the paper: the least-squares pose from every visible landmark (bearings and the
// compass as measurements of (x, y, theta), Gauss-Newton), with its covariance from the
// bearing and compass noise.
//
// Bearings here are in the robot's frame, counter-clockwise from its heading: the visual
// angle of eq. (4) plus the pan angle of eq. (6) (see bearing_from_image). Positions are
// the landmarks' projections on the floor plane (the paper's Xw-Zw plane).
// No function here allocates.

#include <Eigen/Core>
#include <array>
#include <span>

#include "touchline/hal/time.hpp"
#include "touchline/localization/pose_fix.hpp"

namespace touchline::localization {

struct LandmarkBearing {
  Eigen::Vector2d landmark = Eigen::Vector2d::Zero();  // known position, field frame (m)
  double bearing_rad = 0.0;                            // seen at, robot frame, CCW
  double std_rad = 0.0;                                // its standard deviation
};

struct CompassReading {
  double heading_rad = 0.0;  // the robot's heading, field frame
  double std_rad = 0.0;
};

struct SauroConfig {
  // Two sight lines closer than this to parallel are refused (parallel_bearings): the
  // landmarks and the robot are (nearly) collinear and the intersection is meaningless.
  double min_separation_rad = 0.0174532925199432958;  // 1 degree
  int max_iterations = 50;       // Gauss-Newton
  double step_tolerance = 1e-9;  // converged when a step moves less (m and rad)
  // A floor on the standard deviations of the section 3 ellipse: with exact
  // measurements the three fixes coincide and the paper's ellipse would be a point.
  double min_ellipse_std_m = 0.001;
};

// The bearing of a landmark in the robot's frame from its image column: the visual angle
// of eq. (4), beta = atan(u / f), with u the distance right of the principal point (so
// counter-clockwise is minus), plus the head's pan (eq. (6): the optical axis's heading is
// the compass heading plus the pan angle).
double bearing_from_image(double u_px, double focal_px, double pan_rad);

// Section 2: the camera's position from two landmarks and the compass; its covariance by
// linearising the same geometry at the solution (bearing and compass noise). The heading
// is the compass's.
PoseFix sauro_two_landmarks(const LandmarkBearing& a, const LandmarkBearing& b, const CompassReading& compass,
                            hal::Timestamp stamp, const SauroConfig& config = {});

// Section 3: the three pairwise fixes, their bounding rectangle, and the ellipse
// circumscribed to it: the one of least area with axes along x and y, semi-axes sqrt(2)
// times the rectangle's half sides (the paper does not say which of the circumscribed
// ellipses; this is the tightest). The fix is the centre with covariance
// diag(sx^2, sy^2, compass variance).
struct SauroTriangle {
  PoseFix fix;
  std::array<Eigen::Vector2d, 3> pair_fixes{};  // A (L0, L1), B (L1, L2), C (L0, L2)
  Eigen::Vector2d box_min = Eigen::Vector2d::Zero();
  Eigen::Vector2d box_max = Eigen::Vector2d::Zero();
  double semi_axis_x_m = 0.0;  // of the ellipse, before the floor
  double semi_axis_y_m = 0.0;
};
SauroTriangle sauro_three_landmarks(std::span<const LandmarkBearing, 3> seen, const CompassReading& compass,
                                    hal::Timestamp stamp, const SauroConfig& config = {});

// Beyond the paper: the pose (x, y, theta) that best explains every bearing and the
// compass in the weighted least-squares sense, by Gauss-Newton from the closed-form
// intersection of the sight lines; covariance (J^T W J)^-1 at the solution. Two or more
// landmarks.
PoseFix sauro_least_squares(std::span<const LandmarkBearing> seen, const CompassReading& compass,
                            hal::Timestamp stamp, const SauroConfig& config = {});

}  // namespace touchline::localization
