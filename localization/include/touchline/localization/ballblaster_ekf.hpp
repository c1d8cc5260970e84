#pragma once
// Ball Blaster localization (paper 004, section 5): an extended Kalman filter of the pose
// (x, y, theta) of a differential-drive robot, predicted from its wheel travels and
// corrected by the four goal corners its camera sees, as the report describes it.
//
//   5.1    prediction: p' = p + (ds cos(theta + dtheta/2), ds sin(theta + dtheta/2), dtheta),
//          ds = (ds_r + ds_l)/2, dtheta = (ds_r - ds_l)/b, Sigma_delta = diag(k|ds_r|, k|ds_l|),
//          Sigma_p' = Fp Sigma_p Fp^T + Fd Sigma_delta Fd^T (midstep_motion.hpp, shared with
//          WheelOdometry);
//   5.2.1  observation: a goal corner on the floor, seen at azimuth alpha and depression beta
//          from a camera h above it, is at p_f = (h cos(alpha)/tan(beta), h sin(alpha)/tan(beta))
//          in the robot's frame, with Sigma_f = J Sigma_abh J^T, J = d p_f / d(alpha, beta, h);
//   5.2.2  measurement prediction: p_C = R(theta)^T (p_W - (x, y)), Sigma_pred = H Sigma_p H^T;
//   5.2.3  matching: v = p_f - p_C, Sigma_v = Sigma_pred + Sigma_f;
//   5.2.4  estimation: K = Sigma_p H^T Sigma_v^-1, p' = p + K v, Sigma_p' = Sigma_p - K Sigma_v K^T.
//
// The equations as the extracted text prints them are right, but for 5.1, where "p +" is
// lost (see midstep_motion.hpp), and the wording "ds_r and ds_l are the distances travelled
// by the left and right wheels respectively", which has the pair the wrong way round (the
// formula for dtheta makes r the right wheel). The Jacobians of 5.2.1 and 5.2.2 check
// against numeric ones (tests/unit/localization_ballblaster_test.cpp).
//
// Matching. The report skips it: each of its four corners is told apart by the goal's
// colour and the side of the goal it is on. Here an observation may say its colour, its side,
// both or neither; it is matched to the corner, among those it may be, with the smallest
// Mahalanobis distance v^T Sigma_v^-1 v ("the closest match", 5.2.3), and discarded when
// even that is beyond the gate (the report's "chosen threshold", here a chi-square quantile
// of 2 degrees of freedom). Beyond the report, it is also discarded when a second
// candidate is nearly as close (ambiguity_margin_chi2): with the heading a few degrees
// uncertain, a goal's two corners 1.5 m away are both plausible, and the closest is then a
// guess (in the noisy test, guessing made the filter lose the pose in one run of 20).
//
// This is the paper's filter, kept as the paper has it, to be compared with FusingFilter.
// Where it is weaker: the covariance update is Sigma - K Sigma_v K^T (not the Joseph form,
// so rounding can make it lose symmetry or definiteness over a long run); there is no
// floor or ceiling on the covariance, no replay of a late measurement at its capture time
// (an observation is applied to the current pose), and the measurement is the Cartesian
// point p_f, linearised in x and y, where FusingFilter's range and bearing follow the
// error's own shape (a pixel's error is an angle; for a far corner Sigma_f is a long thin
// ellipse along the line of sight). On the tests' data the two filters agree within a few
// percent. corner_range_bearing() turns the same triangulation into a
// RangeBearingMeasurement for FusingFilter. Beyond the paper: inputs are checked
// (non-finite, not positive definite, a wheel travel beyond max_travel_m) and refused
// without touching the state, and the filter reports its health.
//
// Frames: the robot's x ahead, y left; angles counter-clockwise. The report's camera
// frame is the robot's frame (its f_pred puts the camera at the robot's pose); here the pan axis
// may sit `forward_m` ahead of the centre, which adds a constant to p_f (its Jacobian is
// unchanged). Fixed-size Eigen only; nothing allocates after construction.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

#include "touchline/field/field.hpp"
#include "touchline/hal/camera_model.hpp"
#include "touchline/hal/health.hpp"
#include "touchline/hal/time.hpp"
#include "touchline/localization/fusing_filter.hpp"
#include "touchline/localization/pose_estimate.hpp"

namespace touchline::localization {

enum class GoalColour : std::uint8_t { yellow, blue };
// The side of its goal a corner is on, for a robot on the field facing that goal (so the
// image's left corner is the left one).
enum class GoalSide : std::uint8_t { left, right };
std::string_view to_string(GoalColour colour);
std::string_view to_string(GoalSide side);

struct GoalCornerLandmark {
  GoalColour colour = GoalColour::yellow;
  GoalSide side = GoalSide::left;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // p_W, field frame (m)
};
using GoalCornerSet = std::array<GoalCornerLandmark, 4>;

// The four corners of a field model's goals: where each post meets the goal line on the
// floor (the goal's centre -+ half its width across its facing). The goals are found by
// name ("yellow", "blue") or else by colour. Throws std::invalid_argument naming the
// field and what it lacks (no such goal, two of them, a width that is not positive).
GoalCornerSet goal_corners(const field::Field& field);
// The indices in field.goals of the yellow and the blue goal, found the same way.
std::array<std::size_t, 2> goal_indices(const field::Field& field);

// The camera as the triangulation needs it.
struct BallBlasterCamera {
  hal::CameraIntrinsics intrinsics;
  double height_m = 0.075;  // h: the optical centre above the corners (the floor); the report's 75 mm
  double forward_m = 0.0;   // the pan axis ahead of the robot's centre (the report: 0)
};

// The two angles of 5.2.1, for a ray from the camera: alpha its azimuth in the robot's
// frame (counter-clockwise from the heading, the pan included), beta its depression below
// the horizontal (positive for a ray that goes down to the floor).
struct CornerAngles {
  double alpha_rad = 0.0;
  double beta_rad = 0.0;
};

// alpha and beta of the pixel's ray (vision::head_ray, so the lens's distortion is undone)
// through a camera on a head turned by pan and tilt (left and up positive).
CornerAngles corner_angles(const hal::CameraIntrinsics& k, const hal::Pixel& pixel, double pan_rad, double tilt_rad);
// d(alpha, beta) / d(u, v) at the pixel, by central differences (the distortion's inverse
// has no closed form); for the pixel noise's share of Sigma_abh.
Eigen::Matrix2d corner_angles_jacobian(const hal::CameraIntrinsics& k, const hal::Pixel& pixel, double pan_rad,
                                       double tilt_rad);

// 5.2.1: p_f = f_f(alpha, beta, h) from the camera's foot, and its Jacobian
// grad f_f = d p_f / d(alpha, beta, h) as the report prints it (checked numerically).
Eigen::Vector2d triangulate(double alpha_rad, double beta_rad, double height_m);
Eigen::Matrix<double, 2, 3> triangulation_jacobian(double alpha_rad, double beta_rad, double height_m);

// An observed goal corner: p_f and Sigma_f in the robot's frame, and what vision could
// tell of which corner it is (nullopt: unknown, any corner may be it).
struct CornerObservation {
  hal::Timestamp stamp;  // capture time
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();
  std::optional<GoalColour> colour;
  std::optional<GoalSide> side;
};

// How far below the horizontal a ray must point to be triangulated: at a smaller
// depression the corner's distance (h / tan(beta)) is beyond any field and its variance
// beyond use. 0.5 degrees: 8.6 m for the report's 75 mm.
inline constexpr double kMinDepressionRad = 0.0087266462599716479;

// 5.2.1 from the angles, with the report's diagonal Sigma_abh = diag(s_alpha^2, s_beta^2, s_h^2)
// or any positive semi-definite 3x3 one. nullopt when beta is below kMinDepressionRad, or
// an input is not finite, or h is not positive.
std::optional<CornerObservation> observe_corner(const CornerAngles& angles, double height_m, double forward_m,
                                                const Eigen::Matrix3d& sigma_abh, hal::Timestamp stamp);
// 5.2.1 from a corner's pixel: the angles through the camera and the head, and Sigma_abh
// from the pixel's noise (an isotropic std in pixels, carried through d(alpha, beta)/d(u, v),
// which can correlate alpha and beta where the report assumes them independent) and the
// height's. nullopt as above, or when the pixel's noise is not finite and non-negative.
std::optional<CornerObservation> observe_corner(const BallBlasterCamera& camera, const hal::Pixel& pixel,
                                                double pan_rad, double tilt_rad, double pixel_std_px,
                                                double height_std_m, hal::Timestamp stamp);

// The same triangulation for the fusing filter: one goal corner's pixel as a range and
// bearing from the robot's centre to `landmark`, with the covariance
// G Sigma_f G^T (G = d(range, bearing) / d p_f). nullopt as observe_corner, or for a corner
// on the robot's centre.
std::optional<RangeBearingMeasurement> corner_range_bearing(const BallBlasterCamera& camera, const hal::Pixel& pixel,
                                                            double pan_rad, double tilt_rad, double pixel_std_px,
                                                            double height_std_m, const Eigen::Vector2d& landmark,
                                                            hal::Timestamp stamp);
// The conversion alone, for an observation already made.
std::optional<RangeBearingMeasurement> to_range_bearing(const CornerObservation& observation,
                                                        const Eigen::Vector2d& landmark);

// The robot's wheel travels over one odometry step (the report's ds_r, ds_l).
struct WheelTravel {
  double right_m = 0.0;
  double left_m = 0.0;
};

struct BallBlasterEkfConfig {
  double wheel_base_m = 0.15;  // b, between the two wheels
  // 5.1: each wheel's travel has variance k |ds|. The report gives k = 0.05 without a unit.
  // Read in metres, the heading's standard deviation after driving 1 m straight would be
  // sqrt(2 k) / b = 2.1 rad on a 15 cm base: dead reckoning would know nothing after a
  // metre. Read in centimetres (the unit of the report's 18 cm robot), k = 0.05 cm, i.e.
  // 0.0005 m: 2.2 cm per wheel and 0.21 rad after a metre, which the robot's slipping
  // wheels make plausible. That is WheelOdometry's and the simulated world's value, and
  // this default: k_m = k * k_unit_m.
  double k = 0.05;
  double k_unit_m = 0.01;
  // A wheel's travel in one step beyond this is a broken encoder or a wrapped counter,
  // not motion: refused (implausible), as FusingFilter's max_step_m.
  double max_travel_m = 2.0;
  // 5.2.3: an observation whose best match has a squared Mahalanobis distance above this
  // is discarded; 13.82 is the 99.9% quantile of chi-square with 2 degrees of freedom.
  double gate_chi2 = 13.816;
  // An observation is ambiguous, and discarded, when a second candidate's squared
  // Mahalanobis distance is less than this above the best one's: the second is then at
  // least e^-8 (1/3000) as likely. 0 turns the check off (the report's rule alone).
  double ambiguity_margin_chi2 = 16.0;
  // Health: degraded when the position's standard deviation (the larger axis) or the
  // heading's exceeds these, or after this many observations in a row were discarded.
  double healthy_std_xy_m = 0.3;
  double healthy_std_theta_rad = 0.5;
  std::uint32_t degraded_after_rejections = 10;

  double k_m() const { return k * k_unit_m; }
};

// 5.2.2 for one corner: p_C, H = grad f_pred, and Sigma_pred = H Sigma_p H^T.
struct CornerPrediction {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  Eigen::Matrix<double, 2, 3> jacobian = Eigen::Matrix<double, 2, 3>::Zero();
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();
};

// 5.2.3: which corner an observation was matched to, and how far it was from it.
struct CornerMatch {
  FilterOutcome outcome = FilterOutcome::not_started;    // accepted, gated, or why it was refused
  std::size_t corner = 0;                                // into the GoalCornerSet, when matched
  double mahalanobis2 = 0.0;                             // v^T Sigma_v^-1 v of the best candidate
  double runner_up_mahalanobis2 = 0.0;                   // of the second best (infinite: there was none)
  bool ambiguous = false;                                // the runner-up nearly as close: discarded (outcome gated)
  Eigen::Vector2d innovation = Eigen::Vector2d::Zero();  // v
  Eigen::Matrix2d innovation_covariance = Eigen::Matrix2d::Zero();  // Sigma_v
};

struct BallBlasterCounters {
  std::uint64_t predictions = 0;
  std::uint64_t accepted = 0;
  std::uint64_t gated = 0;      // beyond the gate, or ambiguous
  std::uint64_t ambiguous = 0;  // of those, ambiguous
  std::uint64_t refused = 0;    // non-finite or not positive definite input, or before reset
  std::uint32_t consecutive_rejections = 0;
};

class BallBlasterEkf {
 public:
  // Throws std::invalid_argument for a wheel base, k, largest travel, gate or margin that
  // is not positive (k and the margin: non-negative) and finite, or a corner that is not
  // finite.
  BallBlasterEkf(const BallBlasterEkfConfig& config, const GoalCornerSet& corners);

  // Starts from `start` with its covariance, the report's Sigma_p. non_finite or
  // bad_covariance for a start that is not finite or not positive definite (the filter
  // then stays as it was).
  FilterOutcome reset(const PoseEstimate& start);

  // 5.1. non_finite for a travel that is not finite (or a result that is not), implausible
  // for one beyond max_travel_m; the state is then not touched.
  FilterOutcome predict(const WheelTravel& travel);
  // 5.2.2 for corner i of the set.
  CornerPrediction predict_corner(std::size_t corner) const;
  // 5.2.3 alone: the match, without touching the state.
  CornerMatch match(const CornerObservation& observation) const;
  // 5.2.3 and 5.2.4: matched and, when inside the gate, applied.
  CornerMatch update(const CornerObservation& observation);

  bool started() const { return started_; }
  PoseEstimate estimate() const;
  const Eigen::Vector3d& state() const { return x_; }
  const Eigen::Matrix3d& covariance() const { return p_; }
  const GoalCornerSet& corners() const { return corners_; }
  const BallBlasterCounters& counters() const { return counters_; }
  FilterHealth health() const;
  const BallBlasterEkfConfig& config() const { return config_; }

 private:
  void count(FilterOutcome outcome);

  BallBlasterEkfConfig config_;
  GoalCornerSet corners_;
  Eigen::Vector3d x_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d p_ = Eigen::Matrix3d::Identity();
  bool started_ = false;
  BallBlasterCounters counters_;
};

}  // namespace touchline::localization
