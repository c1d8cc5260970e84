#include "touchline/localization/ersow.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "touchline/localization/geometry.hpp"
#include "touchline/vision/omni_ground_model.hpp"
#include "touchline/vision/radial_distance_fit.hpp"

// The paper's section II.D-E, reconstructed. The extracted text keeps the equations' shapes
// but loses most of the figures (8-12) that define their symbols, and reuses letters: in
// eqs. 4-8 a and b are the distances from corner 1 and corner 2 to the robot and c the line
// between the corners; in eqs. 11-15 a is that line and b, c are the distances. Here, always:
// A and B the two corners, d_A and d_B the robot's distances to them, c = |AB| (the paper's
// line C, 3.0 m on its field), c1 = c / 2, C the midpoint of AB.
//
//   eq. 1   r = sqrt((x - x_frame)^2 + (y - y_frame)^2): the pixel's radius from the mirror
//           centre; here (u, v) are already relative to it.
//   eq. 2   beta_1 = atan((x - x_frame) / (y - y_frame)): the corner's angle from the image's
//           vertical axis, in degrees. Here atan2 over the whole turn (the paper's Fig. 10 maps
//           the four quadrants by hand) and in the robot's frame, counter-clockwise from its
//           heading: with u the robot's left and v its back, phi = atan2(u, -v).
//   eq. 3   d = A + B r, or any RadialRange.
//   eq. 4   alpha = arccos((d_A^2 + d_B^2 - c^2) / (2 d_A d_B)): the angle at the robot (law of
//           cosines); used here to refuse a flat triangle.
//   eq. 6   gamma = arccos((c^2 + d_A^2 - d_B^2) / (2 c d_A)): the angle at A. The text prints
//           "2Ca" in the denominator; C there is the line's length c.
//   eq. 5   h_c = sqrt(c1^2 + d_A^2 - 2 c1 d_A cos gamma): the robot's distance to C, from the
//           triangle (A, C, robot) (it equals sqrt((d_A^2 + d_B^2) / 2 - c^2 / 4), Apollonius).
//   eq. 7   theta_2 = arccos((c1^2 + h_c^2 - d_A^2) / (2 c1 h_c)): the angle at C from C->A to
//           C->robot.
//   eq. 8   beta_2 = 180 - theta_2: the angle at C from C->robot to C->B.
//   eq. 9   beta = atan((x_c - x_frame) / (y_c - y_frame)): C's angle in the image. The paper
//           does not say how it finds C in the image; C is on the floor, halfway between the
//           corners, and the mirror's radius-to-distance map is not linear, so the midpoint of
//           the two corner pixels is not C's pixel. Here C is the midpoint of the two corners
//           on the floor in the robot's frame, (d_A u_A + d_B u_B) / 2 with u the unit
//           directions of the bearings, and beta is its bearing.
//   eq. 10  theta_robot = beta: the robot's orientation relative to C (0 when it faces C).
//           The field heading adds the field direction of the line from the robot to C,
//           which eqs. 7-8 give: C->A turned by theta_2 towards the robot's side of AB, and
//           turned round. heading = (direction of C->robot) + 180 - beta.
//   eq. 11  s = (c + d_A + d_B) / 2.
//   eq. 12  (1/2) c t = sqrt(s (s - c)(s - d_A)(s - d_B)): Heron's area, so t is the robot's
//           distance from the line AB (computed in Kahan's ordering, which stays accurate for
//           a flat triangle).
//   eq. 13  p = sqrt(d_A^2 - t^2): the distance along AB from A to the foot of t. The square
//           root loses the sign when the foot is beyond A, away from B; here p is signed,
//           p = d_A cos gamma = (c^2 + d_A^2 - d_B^2) / (2 c), equal to eq. 13 in size.
//   eqs. 14-15  y = y_L2 - t, x = x_L1 + p: the position for the paper's field, whose line
//           runs along x with the robot on its -y side. In general: P = A + p e + side t n,
//           e the unit vector from A to B and n = e turned 90 degrees counter-clockwise.
//
// Heron's formula gives t >= 0: the robot's distance from the line, not its side. The side
// comes from the bearings: rotating the field into the robot's frame keeps orientation, so
// (A - P) x (B - P) > 0 (P left of A->B) exactly when the robot sees B counter-clockwise of A
// within half a turn, i.e. sin(phi_B - phi_A) > 0. That holds for any heading, so the side is
// known before the heading is. Within min_angle_rad of 0 or 180 degrees the side is unknown
// and t is near zero: refused.

namespace touchline::localization {

namespace {
constexpr FixMethod kMethod = FixMethod::ersow;

bool finite_std(double s) { return std::isfinite(s) && s >= 0.0; }

// Heron's area of a triangle with sides x, y, z (eqs. 11-12), in Kahan's form: sorted
// a >= b >= c, area = sqrt((a + (b + c)) (c - (a - b)) (c + (a - b)) (a + (b - c))) / 4.
// 0 for sides that make no triangle.
double heron_area(double x, double y, double z) {
  std::array<double, 3> s{x, y, z};
  std::sort(s.begin(), s.end(), [](double l, double r) { return l > r; });
  const double a = s[0], b = s[1], c = s[2];
  const double q = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
  return q > 0.0 ? 0.25 * std::sqrt(q) : 0.0;
}

// What eqs. 1-3 make of one sighting.
struct Polar {
  double radius_px = 0.0;
  double bearing_rad = 0.0;
  double distance_m = 0.0;
  double slope_m_per_px = 0.0;  // dd/dr at the radius
};

// Eqs. 1-3, and the model's slope by a central difference (one-sided at the edge of the
// model's span). False where the model does not answer.
bool polar(const LCornerSighting& s, const RadialRange& range, double step_px, Polar& out) {
  out.radius_px = std::hypot(s.u_px, s.v_px);                       // eq. 1
  out.bearing_rad = std::atan2(s.u_px, -s.v_px);                    // eq. 2, robot frame
  if (!(out.radius_px > 0.0) || !std::isfinite(out.radius_px)) return false;
  const auto d = range.distance_m(out.radius_px);                   // eq. 3
  if (!d || !(*d > 0.0) || !std::isfinite(*d)) return false;
  out.distance_m = *d;
  const auto lo = range.distance_m(out.radius_px - step_px);
  const auto hi = range.distance_m(out.radius_px + step_px);
  if (lo && hi) out.slope_m_per_px = (*hi - *lo) / (2.0 * step_px);
  else if (hi) out.slope_m_per_px = (*hi - *d) / step_px;
  else if (lo) out.slope_m_per_px = (*d - *lo) / step_px;
  else return false;
  return std::isfinite(out.slope_m_per_px);
}

// The measurement vector of the geometry: (d_A, phi_A, d_B, phi_B).
using Inputs = Eigen::Vector4d;

// Eqs. 4-15 from the distances and bearings, the side of AB given. False when the distances
// make no triangle with the baseline.
bool solve(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Inputs& in, int side, Eigen::Vector3d& pose,
           ErsowSteps* steps) {
  const double da = in(0), phia = in(1), db = in(2), phib = in(3);
  const Eigen::Vector2d ab = b - a;
  const double c = ab.norm();
  const double c1 = 0.5 * c;
  const Eigen::Vector2d e = ab / c;
  const Eigen::Vector2d n(-e.y(), e.x());
  const Eigen::Vector2d mid = 0.5 * (a + b);

  const double cos_alpha = (da * da + db * db - c * c) / (2.0 * da * db);   // eq. 4
  const double cos_gamma = (c * c + da * da - db * db) / (2.0 * c * da);    // eq. 6
  if (!(std::abs(cos_alpha) <= 1.0) || !(std::abs(cos_gamma) <= 1.0)) return false;
  const double h_c = std::sqrt(std::max(c1 * c1 + da * da - 2.0 * c1 * da * cos_gamma, 0.0));  // eq. 5
  if (!(h_c > 0.0)) return false;
  const double theta2 = std::acos(std::clamp((c1 * c1 + h_c * h_c - da * da) / (2.0 * c1 * h_c), -1.0, 1.0));  // eq. 7
  const double beta2 = std::numbers::pi - theta2;                          // eq. 8

  // Eq. 9: C in the robot's frame, the floor midpoint of the two corners, and its bearing.
  const Eigen::Vector2d c_robot = 0.5 * (da * Eigen::Vector2d(std::cos(phia), std::sin(phia)) +
                                         db * Eigen::Vector2d(std::cos(phib), std::sin(phib)));
  const double beta = std::atan2(c_robot.y(), c_robot.x());
  // Eq. 10 with eqs. 7-8: the field direction from C to the robot is C->A turned by theta_2
  // towards the robot's side (clockwise from C->A when the robot is left of A->B).
  const Eigen::Vector2d to_a = a - mid;
  const double c_to_robot = std::atan2(to_a.y(), to_a.x()) - side * theta2;
  const double heading = hal::wrap_angle(c_to_robot + std::numbers::pi - beta);

  // Eqs. 11-15.
  const double t = 2.0 * heron_area(c, da, db) / c;  // eqs. 11-12
  const double p = da * cos_gamma;                   // eq. 13, signed
  const Eigen::Vector2d position = a + p * e + static_cast<double>(side) * t * n;  // eqs. 14-15
  pose << position.x(), position.y(), heading;

  if (steps) {
    steps->distance_a_m = da;
    steps->distance_b_m = db;
    steps->bearing_a_rad = phia;
    steps->bearing_b_rad = phib;
    steps->baseline_m = c;
    steps->alpha_rad = std::acos(cos_alpha);
    steps->gamma_rad = std::acos(cos_gamma);
    steps->h_c_m = h_c;
    steps->theta2_rad = theta2;
    steps->beta2_rad = beta2;
    steps->beta_rad = beta;
    steps->height_m = t;
    steps->along_m = p;
    steps->side = side;
  }
  return pose.allFinite();
}

PoseFix make_fix(const Eigen::Vector3d& pose, const Eigen::Matrix3d& cov, hal::Timestamp stamp) {
  PoseFix f;
  f.method = kMethod;
  f.status = FixStatus::ok;
  f.stamp = stamp;
  f.landmarks = 2;
  f.estimate.pose = {pose.x(), pose.y(), hal::wrap_angle(pose.z())};
  set_covariance(f.estimate, cov);
  return f;
}
}  // namespace

LinearRadialRange::LinearRadialRange(double a_m, double b_m_per_px, double min_radius_px, double max_radius_px)
    : a_m_(a_m), b_m_per_px_(b_m_per_px), min_px_(min_radius_px), max_px_(max_radius_px) {}

std::optional<double> LinearRadialRange::distance_m(double radius_px) const {
  if (!(radius_px >= min_px_ && radius_px <= max_px_)) return std::nullopt;
  const double d = a_m_ + b_m_per_px_ * radius_px;  // eq. 3
  if (!(d > 0.0) || !std::isfinite(d)) return std::nullopt;
  return d;
}

std::optional<double> LinearRadialRange::radius_px(double d_m) const {
  if (!(b_m_per_px_ != 0.0)) return std::nullopt;
  const double r = (d_m - a_m_) / b_m_per_px_;
  if (!distance_m(r)) return std::nullopt;
  return r;
}

std::optional<double> CurveRadialRange::distance_m(double radius_px) const { return curve_->distance_m(radius_px); }

std::optional<double> MirrorRadialRange::distance_m(double radius_px) const { return model_->distance_m(radius_px); }

std::optional<LCornerSighting> l_corner_sighting(const field::Field& field, std::size_t index, double u_px,
                                                 double v_px, double std_px) {
  if (index >= field.corners.size() || index > 0xffff || field.corners[index].kind != "L") return std::nullopt;
  LCornerSighting s;
  s.u_px = u_px;
  s.v_px = v_px;
  s.std_px = std_px;
  s.corner_index = static_cast<std::uint16_t>(index);
  s.corner = Eigen::Vector2d(field.corners[index].position[0], field.corners[index].position[1]);
  return s;
}

PoseFix ersow_fix(const LCornerSighting& a, const LCornerSighting& b, const RadialRange& range, hal::Timestamp stamp,
                  const ErsowConfig& config, ErsowSteps* steps) {
  auto refuse = [&](FixStatus s) { return invalid_fix(kMethod, s, stamp, 2); };
  for (const auto* s : {&a, &b}) {
    if (!std::isfinite(s->u_px) || !std::isfinite(s->v_px) || !finite_std(s->std_px) || !s->corner.allFinite())
      return refuse(FixStatus::bad_measurement);
  }
  if (!finite_std(config.range_model_std_m)) return refuse(FixStatus::bad_measurement);
  const double baseline = (b.corner - a.corner).norm();
  if (a.corner_index == b.corner_index || baseline == 0.0) return refuse(FixStatus::same_landmark_twice);
  if (!(baseline >= config.min_baseline_m)) return refuse(FixStatus::landmarks_too_close);

  Polar pa, pb;
  if (!polar(a, range, config.slope_step_px, pa) || !polar(b, range, config.slope_step_px, pb))
    return refuse(FixStatus::outside_range_model);
  if (steps) {
    steps->radius_a_px = pa.radius_px;
    steps->radius_b_px = pb.radius_px;
  }

  // The side of AB from the bearings, and the flat triangles refused: by the bearings (the
  // side is unknown) and by the distances (eq. 4: no triangle, or Heron's height near zero).
  const double min_sin = std::sin(config.min_angle_rad);
  const double separation = std::sin(pb.bearing_rad - pa.bearing_rad);
  if (!(std::abs(separation) >= min_sin)) return refuse(FixStatus::degenerate_triangle);
  const int side = separation > 0.0 ? 1 : -1;
  const double da = pa.distance_m, db = pb.distance_m;
  const double cos_alpha = (da * da + db * db - baseline * baseline) / (2.0 * da * db);
  if (!(std::abs(cos_alpha) <= std::cos(config.min_angle_rad))) return refuse(FixStatus::degenerate_triangle);

  const Inputs in(da, pa.bearing_rad, db, pb.bearing_rad);
  Eigen::Vector3d pose;
  if (!solve(a.corner, b.corner, in, side, pose, steps)) return refuse(FixStatus::degenerate_triangle);

  // The covariance. Isotropic pixel noise s splits into s along the radius and s across it,
  // independent: var(d) = (dd/dr s)^2 (plus the model's own error), var(phi) = (s / r)^2.
  // Then the geometry's Jacobian over (d_A, phi_A, d_B, phi_B), by central differences (the
  // side held: it is constant away from the refused flat triangles).
  const double sa = std::max(a.std_px, config.min_pixel_std_px);
  const double sb = std::max(b.std_px, config.min_pixel_std_px);
  const double model_var = config.range_model_std_m * config.range_model_std_m;
  const Eigen::Vector4d input_var(pa.slope_m_per_px * pa.slope_m_per_px * sa * sa + model_var,
                                  (sa / pa.radius_px) * (sa / pa.radius_px),
                                  pb.slope_m_per_px * pb.slope_m_per_px * sb * sb + model_var,
                                  (sb / pb.radius_px) * (sb / pb.radius_px));
  Eigen::Matrix<double, 3, 4> jacobian;
  for (int k = 0; k < 4; ++k) {
    const double h = (k % 2 == 0) ? 1e-6 * std::max(1.0, in(k)) : 1e-7;
    Inputs up = in, down = in;
    up(k) += h;
    down(k) -= h;
    Eigen::Vector3d pu, pd;
    if (!solve(a.corner, b.corner, up, side, pu, nullptr) || !solve(a.corner, b.corner, down, side, pd, nullptr))
      return refuse(FixStatus::ill_conditioned);
    Eigen::Vector3d diff = pu - pd;
    diff.z() = hal::wrap_angle(diff.z());
    jacobian.col(k) = diff / (2.0 * h);
  }
  Eigen::Matrix3d cov = jacobian * input_var.asDiagonal() * jacobian.transpose();
  cov = (0.5 * (cov + cov.transpose())).eval();  // eval: the transpose must not read what is being written
  if (!cov.allFinite() || !is_covariance(cov) || Eigen::LLT<Eigen::Matrix3d>(cov).info() != Eigen::Success)
    return refuse(FixStatus::ill_conditioned);
  // The height's standard deviation: the position's along the normal of AB.
  const Eigen::Vector2d e = (b.corner - a.corner) / baseline;
  const Eigen::Vector2d normal(-e.y(), e.x());
  const double height_std = std::sqrt(normal.dot(cov.topLeftCorner<2, 2>() * normal));
  const Eigen::Vector2d from_a = pose.head<2>() - a.corner;
  const double height = std::abs(e.x() * from_a.y() - e.y() * from_a.x());
  if (!(height_std <= config.max_relative_height_std * height)) return refuse(FixStatus::ill_conditioned);
  return make_fix(pose, cov, stamp);
}

}  // namespace touchline::localization
