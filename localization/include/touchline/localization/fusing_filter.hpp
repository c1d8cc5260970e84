#pragma once
// The fusing filter (issue #9, item 3): one extended Kalman filter of the robot's pose
// (x, y, theta) in the field frame, for every robot, whatever it measures.
//
//   predict  from odometry increments: the body's displacement (dx, dy, dtheta) in the
//            robot's frame with its covariance, applied along the mid-step heading as
//            WheelOdometry does (the Ball Blaster model, paper 004 section 5.1);
//   update   from a bearing to a known landmark, a range-and-bearing pair, a compass
//            heading, or a full pose fix, each with its own covariance.
//
// Every update wraps its angular innovations, gates on the Mahalanobis distance against a
// chi-square threshold for its dimension, and updates the covariance in Joseph form; the
// covariance is then made symmetric and held between a floor and a ceiling. Inputs that
// are not finite, covariances that are not positive definite, and geometry that cannot
// be linearised are rejected before they touch the state, and counted by reason.
//
// Vision arrives late. Every input carries its capture time; the filter keeps the last
// kHistory odometry steps (the increment, the state it predicted, and the measurements
// applied in that step), so a late measurement is applied at its capture time and the
// steps after it are predicted again: the result is the one the filter would have had if
// the measurement had come on time. A measurement older than the history is rejected.
//
// Fixed-size Eigen and fixed arrays only: nothing allocates after construction. The
// history makes the filter about 72 KB: keep it in a task or on the heap, not on a small
// thread stack.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "touchline/hal/geometry.hpp"
#include "touchline/hal/health.hpp"
#include "touchline/hal/time.hpp"
#include "touchline/localization/odometry_increment.hpp"
#include "touchline/localization/pose_estimate.hpp"
#include "touchline/localization/pose_fix.hpp"

namespace touchline::localization {

// The bearing of a landmark at a known field position, counter-clockwise from the robot's
// heading, taken from a sensor `sensor_forward_m` ahead of the robot's centre on its
// heading (a camera on a head mounted ahead of the wheels; 0: from the centre).
struct BearingMeasurement {
  hal::Timestamp stamp;  // capture time
  double landmark_x_m = 0.0;
  double landmark_y_m = 0.0;
  double bearing_rad = 0.0;
  double variance_rad2 = 0.0;
  double sensor_forward_m = 0.0;
};

// Range and bearing of a landmark at a known field position; row-major covariance of
// (range, bearing).
struct RangeBearingMeasurement {
  hal::Timestamp stamp;
  double landmark_x_m = 0.0;
  double landmark_y_m = 0.0;
  double range_m = 0.0;
  double bearing_rad = 0.0;
  std::array<double, 4> covariance{};
};

// The robot's heading in the field frame (a compass, already turned from magnetic north
// to the field's x axis).
struct CompassMeasurement {
  hal::Timestamp stamp;
  double heading_rad = 0.0;
  double variance_rad2 = 0.0;
};

// A full pose fix: pose and row-major covariance of (x, y, theta). The methods' PoseFix
// goes in through update(const PoseFix&), which checks that it is valid and converts.
struct PoseFixMeasurement {
  hal::Timestamp stamp;
  hal::Pose2 pose;
  std::array<double, 9> covariance{};
};

// What became of one input.
enum class FilterOutcome : std::uint8_t {
  accepted,
  gated,           // Mahalanobis distance beyond the chi-square gate of its dimension
  non_finite,      // a NaN or an infinity in the value, the covariance or the stamp's result
  bad_covariance,  // not symmetric positive definite (zero, negative, asymmetric)
  degenerate,      // geometry that cannot be linearised (a landmark on the robot)
  too_old,         // captured before the oldest step of the history
  implausible,     // an odometry step longer than the configured maximum
  out_of_order,    // an odometry increment not later than the one before it
  history_full,    // the step it belongs to already holds kMeasurementsPerStep measurements
  invalid_fix,     // a PoseFix whose method failed (its status says why)
  not_started,     // before reset()
};
std::string_view to_string(FilterOutcome outcome);

struct FusingFilterConfig {
  // Chi-square gates for 1, 2 and 3 measurement dimensions; the defaults are the
  // 99.9% quantiles (10.83, 13.82, 16.27), so a consistent filter rejects one good
  // measurement in a thousand.
  std::array<double, 3> gate_chi2{10.828, 13.816, 16.266};
  // Covariance floor: no direction's standard deviation below these (m, m, rad), so the
  // filter never becomes so sure that it ignores every measurement.
  double floor_std_xy_m = 1e-4;
  double floor_std_theta_rad = 1e-5;
  // Covariance ceiling: no axis's standard deviation above these; beyond the field, an
  // uncertainty means only "lost", and an unbounded one ends in overflow.
  double ceiling_std_xy_m = 100.0;
  double ceiling_std_theta_rad = 10.0;
  // Health: degraded when the position's standard deviation (the larger axis) or the
  // heading's exceeds these, or when `degraded_after_rejections` measurements in a row
  // were rejected, or as many of the position gated in a row (a kidnapped robot's compass
  // is still taken, and would hide that every landmark is refused).
  double healthy_std_xy_m = 0.5;
  double healthy_std_theta_rad = 0.5;
  std::uint32_t degraded_after_rejections = 10;
  // Lost: this many measurements of the position gated in a row, with none accepted in
  // between (the compass does not count: it says nothing of where the robot is), and the
  // covariance is widened by these standard deviations, back to where the measurements
  // are let in again. A robot pushing against an obstacle while its wheels turn has
  // odometry that drives it off, and then gates every landmark for good. 0: never.
  std::uint32_t widen_after_gated = 0;
  double widen_std_xy_m = 0.3;
  double widen_std_theta_rad = 0.2;
  // An odometry step beyond these is a broken encoder or a wrapped counter, not motion.
  double max_step_m = 2.0;
  double max_step_rad = 3.2;
};

struct FilterCounters {
  std::uint64_t predictions = 0;
  std::uint64_t accepted = 0;
  std::uint64_t gated = 0;
  std::uint64_t non_finite = 0;
  std::uint64_t bad_covariance = 0;
  std::uint64_t degenerate = 0;
  std::uint64_t too_old = 0;
  std::uint64_t implausible = 0;
  std::uint64_t out_of_order = 0;
  std::uint64_t history_full = 0;
  std::uint64_t invalid_fix = 0;
  std::uint64_t not_started = 0;
  std::uint64_t late = 0;            // measurements applied in the past and replayed to now
  std::uint64_t floor_applied = 0;   // covariance raised to the floor
  std::uint64_t ceiling_applied = 0; // covariance cut to the ceiling
  std::uint32_t consecutive_rejections = 0;
  std::uint32_t consecutive_position_gated = 0;  // since the last accepted measurement of the position
  std::uint64_t widened = 0;                     // times widen_after_gated widened the covariance
  std::uint64_t travel_discounted = 0;           // times discount_travel() took travel back
  double travel_discounted_m = 0.0;              // the travel it took back, in all
};

// The Kalman innovation of one measurement, for a caller that weighs filters against each
// other (the multi-hypothesis filter): its dimension M, its normalised innovation squared
// nu^T S^-1 nu, and ln det S. dimension 0: the measurement never reached the Kalman update
// (rejected by its input checks, too old, degenerate geometry).
struct Innovation {
  int dimension = 0;
  double nis = 0.0;
  double log_det_s = 0.0;
};

struct FilterHealth {
  hal::HealthState state = hal::HealthState::failed;
  std::string_view message;  // static text: building it allocates nothing
};

class FusingFilter {
 public:
  static constexpr std::size_t kHistory = 32;               // odometry steps kept
  static constexpr std::size_t kMeasurementsPerStep = 16;  // measurements kept per step

  // Throws std::invalid_argument for a configuration that is not positive and finite.
  explicit FusingFilter(const FusingFilterConfig& config = {});

  // The checks predict() makes of an increment that do not depend on the filter's state:
  // finite, covariance positive semi-definite, a step within the configured maximum.
  static FilterOutcome check(const OdometryIncrement& increment, const FusingFilterConfig& config);

  // Starts from `start` (its pose and covariance) at time `stamp`, forgetting the
  // history. A non-finite or non-positive-definite start is rejected.
  FilterOutcome reset(const PoseEstimate& start, hal::Timestamp stamp);

  FilterOutcome predict(const OdometryIncrement& increment);
  FilterOutcome update(const BearingMeasurement& m);
  FilterOutcome update(const RangeBearingMeasurement& m);
  FilterOutcome update(const CompassMeasurement& m);
  FilterOutcome update(const PoseFixMeasurement& m);
  // A localization method's fix, at its capture time; an invalid one is counted, not used.
  FilterOutcome update(const PoseFix& fix);

  // The wheels turned between `from` and `to` but the robot did not move (a stall
  // detector says so): the translation of every odometry step ending in (from, to] is
  // taken back, its length added to that step's noise (so a false alarm costs
  // confidence, not position), and the steps after it are replayed. A step older than
  // the history's second-oldest is not changed. Returns the travel taken back.
  double discount_travel(hal::Timestamp from, hal::Timestamp to);

  bool started() const { return count_ > 0; }
  // The current estimate, at time stamp().
  PoseEstimate estimate() const;
  const Eigen::Vector3d& state() const { return x_; }
  const Eigen::Matrix3d& covariance() const { return p_; }
  hal::Timestamp stamp() const;
  // The capture time of the oldest measurement that can still be applied.
  hal::Timestamp oldest_stamp() const;

  // The innovation of the measurement the latest update() submitted, computed against the
  // state at its capture time (so for a late one, in the replay); gated ones included.
  const Innovation& last_innovation() const { return last_innovation_; }

  const FilterCounters& counters() const { return counters_; }
  FilterHealth health() const;
  const FusingFilterConfig& config() const { return config_; }

 private:
  enum class Kind : std::uint8_t { bearing, range_bearing, compass, pose_fix };
  // Any measurement, as the history keeps it: trivially copyable, fixed size.
  struct Stored {
    Kind kind = Kind::compass;
    FilterOutcome outcome = FilterOutcome::accepted;  // of its latest application
    hal::Timestamp stamp;
    std::array<double, 3> z{};
    std::array<double, 2> landmark{};
    std::array<double, 9> r{};  // row-major, of the kind's dimension
  };
  struct Step {
    hal::Timestamp stamp;             // end of the odometry increment (or the reset)
    OdometryIncrement increment;      // unused for the reset step
    Eigen::Vector3d prior_x;          // after the prediction, before the measurements
    Eigen::Matrix3d prior_p;
    std::array<Stored, kMeasurementsPerStep> measurements{};
    std::size_t measurement_count = 0;
  };

  FilterOutcome submit(const Stored& m);
  FilterOutcome submit_if_sound(const Stored& m, FilterOutcome checks);
  FilterOutcome apply(const Stored& m);
  template <int M>
  FilterOutcome correct(const Eigen::Matrix<double, M, 1>& innovation, const Eigen::Matrix<double, M, 3>& h,
                        const Eigen::Matrix<double, M, M>& r);
  bool propagate(const OdometryIncrement& u);
  void bound_noise(std::array<double, 9>& q) const;
  void condition();
  // Replays from the step `age` steps back; the innovation of that step's measurement
  // number `target` becomes last_innovation_.
  void replay_from(std::size_t age, std::size_t target = kMeasurementsPerStep);
  // Counts a gated measurement of the position, and widens the covariance (now and in the
  // history's priors, so a replay keeps it) after widen_after_gated of them in a row.
  void note_position_outcome(const Stored& m, FilterOutcome outcome);
  void count(FilterOutcome outcome, int delta);
  Step& step_at_age(std::size_t age);  // 0: the newest
  const Step& step_at_age(std::size_t age) const;

  FusingFilterConfig config_;
  Eigen::Vector3d floor_scale_;    // 1 / floor std per axis
  Eigen::Vector3d ceiling_var_;    // ceiling variance per axis
  Eigen::Vector3d x_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d p_ = Eigen::Matrix3d::Identity();
  std::array<Step, kHistory> history_{};
  std::size_t newest_ = 0;  // index of the newest step in history_
  std::size_t count_ = 0;   // steps held, at most kHistory
  FilterCounters counters_;
  Innovation innovation_;       // of the latest Kalman update, gated or not
  Innovation last_innovation_;  // of the measurement the latest update() submitted
};

}  // namespace touchline::localization
