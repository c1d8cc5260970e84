#include "touchline/localization/pose_fix.hpp"

#include "touchline/localization/geometry.hpp"

namespace touchline::localization {

std::string_view name(FixMethod method) {
  switch (method) {
    case FixMethod::none: return "none";
    case FixMethod::sauro_two_landmarks: return "sauro-two-landmarks";
    case FixMethod::sauro_three_landmarks: return "sauro-three-landmarks";
    case FixMethod::sauro_least_squares: return "sauro-least-squares";
    case FixMethod::sanbot: return "sanbot";
    case FixMethod::ersow: return "ersow";
    case FixMethod::avbsls: return "avbsls";
    case FixMethod::landmark_pair: return "landmark_pair";
  }
  return "unknown";
}

std::string_view describe(FixStatus status) {
  switch (status) {
    case FixStatus::ok: return "ok";
    case FixStatus::no_measurement: return "no fix computed";
    case FixStatus::too_few_landmarks: return "too few landmarks for this method";
    case FixStatus::bad_measurement:
      return "a measurement or its standard deviation is not finite, or a range is not positive";
    case FixStatus::parallel_bearings:
      return "the sight lines are (nearly) parallel: the landmarks are collinear with the robot";
    case FixStatus::landmark_behind: return "the solution puts a landmark behind the bearing it was seen at";
    case FixStatus::not_converged: return "the least-squares iteration did not converge";
    case FixStatus::code_seen_from_behind:
      return "the coded landmark's sighting puts the camera behind its printed side";
    case FixStatus::ill_conditioned:
      return "the geometry is too close to degenerate for a reliable covariance";
    case FixStatus::same_landmark_twice: return "two measurements name the same landmark";
    case FixStatus::landmarks_too_close: return "the landmarks are too near each other for a usable geometry";
    case FixStatus::degenerate_triangle:
      return "the distances make no triangle with the landmarks, or the robot is on the line through them";
    case FixStatus::outside_range_model: return "the distance model has no value at the measured pixel radius";
    case FixStatus::feature_not_measured: return "the method needs a feature the frame did not give";
    case FixStatus::unknown_landmark: return "the code's payload is not a landmark of this field";
  }
  return "unknown status";
}

Eigen::Matrix3d covariance_matrix(const PoseEstimate& e) {
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = e.cov(r, c);
  return m;
}

void set_covariance(PoseEstimate& e, const Eigen::Matrix3d& cov) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) e.covariance[static_cast<std::size_t>(r * 3 + c)] = 0.5 * (cov(r, c) + cov(c, r));
}

double pose_nees(const PoseEstimate& e, const hal::Pose2& truth) {
  Gaussian3 g;
  g.cov = covariance_matrix(e);
  // Mean at the error, truth at zero: the heading difference wrapped first.
  g.mean << e.pose.x_m - truth.x_m, e.pose.y_m - truth.y_m, hal::wrap_angle(e.pose.theta_rad - truth.theta_rad);
  return mahalanobis_squared(g, Eigen::Vector3d::Zero());
}

double position_nees(const PoseEstimate& e, const hal::Pose2& truth) {
  Gaussian2 g;
  g.cov << e.cov(0, 0), e.cov(0, 1), e.cov(1, 0), e.cov(1, 1);
  g.mean << e.pose.x_m - truth.x_m, e.pose.y_m - truth.y_m;
  return mahalanobis_squared(g, Eigen::Vector2d::Zero());
}

}  // namespace touchline::localization
