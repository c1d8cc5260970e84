#pragma once
// SanBot self-localization (paper 003, Rostkowska, Skrzypczynski, sec. 4.2 and 4.4): a
// coded landmark carries its own pose (centre, the direction its printed side faces, its
// size), and one sighting of it gives the robot's whole pose.
//
// The paper's measurement, eqs. (1)-(4): the distance along the optical axis
// z_y = f h_L / h_I (1), the sideways offset d = d_p h_L / h_I (3), the viewing angle from
// the code's width, alpha = arccos(w_I / w_L) (2), or from the offset, alpha = atan(d / z_y)
// (4). The pose, eqs. (7)-(8): theta_R = alpha + theta_L - 180 deg, and
// x_R = x_L +- d, y_R = y_L +- z_y, with signs chosen by where the landmark is (right or
// left, ahead or turned round). Those signs are the rotation for a robot that looks along
// the y axis; for a code on a wall facing +-x, or at any other angle (the paper's own L2
// faces 210 deg), they give the wrong position. Eq. (7) with eq. (4) also assumes the robot
// stands on the code's normal.
//
// Here, the general form. The sighting is the range r and bearing beta of the code's
// centre in the robot's frame, and the code's orientation alpha: the angle from the
// direction into the code (its inward normal, theta_L + pi) to the optical axis,
// counter-clockwise, which is the paper's alpha of eqs. (2) and (7) (eq. (2) gives its
// magnitude: a code turned by alpha from the image plane is foreshortened by cos alpha).
// Then, in the field,
//   theta_R = theta_L + pi + alpha                                   (eq. 7)
//   p_R = p_L - r (cos(theta_R + beta), sin(theta_R + beta))
//       = p_L + r (cos(theta_L + alpha + beta), sin(theta_L + alpha + beta))
// the rotation of the sighting by the robot's heading, which eq. (8)'s signs approximate
// for theta_R = +-90 deg. The camera sees the printed side when the direction from the
// code to it, theta_L + alpha + beta, is within 90 degrees of theta_L.
// The covariance is J diag(s_r^2, s_beta^2, s_alpha^2) J^T, J the Jacobian of
// (x, y, theta) in (r, beta, alpha), plus K diag(s_c^2, s_c^2, s_L^2) K^T for the code's
// own pose, K the Jacobian in (x_L, y_L, theta_L).
// Nothing here allocates.

#include <Eigen/Core>
#include <array>
#include <optional>

#include "touchline/hal/camera_model.hpp"
#include "touchline/hal/time.hpp"
#include "touchline/localization/pose_fix.hpp"

namespace touchline::localization {

struct CodedLandmarkPose {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  // field frame, floor plane (m)
  double facing_rad = 0.0;                           // direction the printed side faces
  // How well the code's pose is known (surveyed, or printed in its payload): standard
  // deviations of each coordinate of its centre and of its facing. Zero: exact.
  double center_std_m = 0.0;
  double facing_std_rad = 0.0;
};

struct CodeSighting {
  double range_m = 0.0;        // to the code's centre, floor plane
  double bearing_rad = 0.0;    // of the centre, robot frame, counter-clockwise
  double orientation_rad = 0.0;  // alpha, above (the paper's eq. 7)
  double range_std_m = 0.0;
  double bearing_std_rad = 0.0;
  double orientation_std_rad = 0.0;
};

// The robot's pose from one sighting of one coded landmark (the general form above).
PoseFix sanbot_fix(const CodedLandmarkPose& landmark, const CodeSighting& sighting, hal::Timestamp stamp);

// The paper's image measurements of a square code of side `side_m` on a pinhole camera
// with focal length `focal_px`, turned into a sighting (without its standard deviations):
// the code's image height is the mean of its left and right edges' heights; eqs. (1) and
// (3) give z_y and d (offset_px is the centre's distance right of the principal point),
// so r = hypot(z_y, d) and beta = -atan(d / z_y) (eq. (4), counter-clockwise); eq. (2)
// gives |alpha| = arccos(width / height) (a square code's unforeshortened width is its
// height), and the nearer (taller) edge its sign: the left edge taller means alpha < 0.
// First order in the code's size over its distance, as the paper's equations are, and
// eq. (2) is exact only for a code at the image's centre (off-centre, the width also
// shrinks with the offset times sin alpha).
struct CodeImage {
  double focal_px = 0.0;
  double left_edge_px = 0.0;   // height of the code's left edge in the image
  double right_edge_px = 0.0;
  double width_px = 0.0;       // between its left and right edges
  double offset_px = 0.0;      // of its centre, right of the principal point
};
// nullopt when a size is not positive or not finite.
std::optional<CodeSighting> sighting_from_image(const CodeImage& image, double side_m);

// The measurements above from a code's four corners in a distortion-free perspective image
// (top-left, top-right, bottom-right, bottom-left, as printed): each edge's height is its
// length, the width the mean of the top and bottom edges', and the centre the crossing of
// the diagonals (where a plane square's centre projects; the corners' mean is off it when
// the code is turned).
CodeImage code_image(const std::array<hal::Pixel, 4>& corners, const hal::CameraIntrinsics& k);

// The sighting from the code's two vertical edges, each placed on the floor plane by eqs. (1)
// and (3) on its own: an edge of image height h at column u is at depth z = f_y s / h along
// the optical axis and (u - c_x) z / f_x to its right. The code's centre is the two edges'
// midpoint and its orientation the line between them. Where eq. (2) takes the viewing angle
// from the foreshortened width, which is exact only at the image's centre (off it, the
// perspective stretch makes a code a few degrees aside look wider than tall, and eq. (2)
// reads zero), this is exact for an upright code at the camera's height anywhere in the
// image; both read the angle from sub-pixel differences of a far code's edges.
// Corners as for code_image; nullopt when an edge has no positive height or lies behind.
std::optional<CodeSighting> sighting_from_edges(const std::array<hal::Pixel, 4>& corners,
                                                const hal::CameraIntrinsics& k, double side_m);

}  // namespace touchline::localization
