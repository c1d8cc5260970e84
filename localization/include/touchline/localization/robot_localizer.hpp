#pragma once
// What the robot's localization task runs (method "fused"): the fusing filter, fed with
// the odometry task's steps, the compass's headings and the camera's percepts, each at its
// own capture time.
//
//   odometry   every OdometryStep not seen yet, in order; a gap in their sequence (the
//              task fell behind the ring) is counted, since the motion in it is lost;
//   compass    each new sample, turned into the field frame by the board's offset, its
//              variance the sensor's own but no less than `compass_min_std_rad` (a
//              compass's bias and the motors' disturbance are not white noise);
//   percepts   each goal corner on the floor as a range and a bearing from the robot's
//              centre (Ball Blaster 4.5 and 5.2.1: the pipeline triangulates it from the
//              camera's height), matched to its field position by the goal's colour and
//              its side; range noise relative with a floor, bearing noise absolute;
//              and each landmark pole found whole (AVBSLS 4.2's completeness) as a
//              bearing from the camera, `camera_forward_m` ahead of the centre.
//
//   fixes      a paper method's pose fixes (paper_method.hpp), when the board fuses them.
//
// Late measurements are the filter's business (its history); a measurement the filter
// rejects is counted by kind.
//
// With `multi_hypothesis`, the filter is a MultiHypothesisFilter (up to 12 fusing
// filters) fed the same way, and each goal seen with both its corners also gives a
// landmark_pair_fix: a fix that every hypothesis gates out (the robot was carried away)
// spawns a new hypothesis there, instead of being lost.
//
// For comparison, the same inputs can also drive the Ball Blaster report's own EKF
// (ballblaster_ekf.hpp): each odometry step turned back into the two wheels' travels, each
// frame's goal corners triangulated from their pixels as section 5.2.1 does. It is the
// paper's filter as written: it applies a frame's corners to its newest state, whatever
// the frame's age. Its estimate is only scored; the robot acts on the fusing filter's.
//
// Nothing here allocates after construction.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>

#include "touchline/field/field.hpp"
#include "touchline/hal/compass.hpp"
#include "touchline/localization/ballblaster_vision.hpp"
#include "touchline/localization/fusing_filter.hpp"
#include "touchline/localization/multi_hypothesis_filter.hpp"
#include "touchline/localization/odometry_steps.hpp"
#include "touchline/vision/frame_pipeline.hpp"
#include "touchline/vision/omni_candidates.hpp"

namespace touchline::localization {

struct RobotLocalizerConfig {
  FusingFilterConfig filter;
  bool multi_hypothesis = false;       // a MultiHypothesisFilter instead of one FusingFilter
  MultiHypothesisConfig hypotheses;    // its settings (its `filter` is replaced by the one above)
  PoseEstimate start;  // where the robot starts, and how sure of it
  bool use_compass = true;
  double compass_offset_rad = 0.0;  // the compass's reading when the robot faces the field's +x
  double compass_min_std_rad = 0.0;
  bool use_goal_corners = true;
  double corner_range_rel_std = 0.05;
  double corner_range_min_std_m = 0.02;
  double corner_bearing_std_rad = 0.02;
  bool use_poles = true;
  double pole_bearing_std_rad = 0.02;
  double camera_forward_m = 0.0;  // where the camera's bearings are taken from
  // The omni camera's landmark candidates (SanBot sec. 4.3) as bearings of the field's coded
  // landmarks: a candidate whose bearing is within the gate of exactly one code's predicted
  // bearing (from the estimate, the code facing the robot), and the nearest candidate to it.
  bool use_candidates = false;
  double candidate_bearing_std_rad = 0.0175;  // the paper's Table 1: about a degree
  double candidate_gate_rad = 0.07;
  // The Ball Blaster EKF alongside (a differential drive's wheel base, the corners' vision).
  struct BallBlaster {
    BallBlasterEkfConfig ekf;
    CornerVision vision;
  };
  std::optional<BallBlaster> ballblaster;
};

struct MeasurementCounts {
  std::uint64_t offered = 0;
  std::uint64_t accepted = 0;
  std::uint64_t rejected = 0;  // by the filter: gated, too old, bad input (its counters say which)
};

struct RobotLocalizerCounters {
  std::uint64_t odometry_steps = 0;
  std::uint64_t odometry_steps_lost = 0;  // closed by the odometry task, never seen here
  std::uint64_t odometry_rejected = 0;
  std::uint64_t frames = 0;         // percepts of processed frames read
  std::uint64_t frames_missed = 0;  // percepts published but overwritten before they were read
  MeasurementCounts compass;
  MeasurementCounts goal_corners;
  MeasurementCounts poles;
  MeasurementCounts goal_pair_fixes;      // multi_hypothesis: a goal's two corners as one fix
  MeasurementCounts ballblaster_corners;  // offered to and accepted by the Ball Blaster EKF
  MeasurementCounts fixes;  // a paper method's pose fixes ([localization] fuse)
  MeasurementCounts candidates;  // omni candidates matched to a coded landmark
};

class RobotLocalizer {
 public:
  static constexpr std::size_t kMaxGoals = vision::Percepts::kMaxGoals;

  // Throws std::invalid_argument for a configuration that is not finite and positive
  // where it must be, or a field with more goals than the percepts can carry.
  RobotLocalizer(const RobotLocalizerConfig& config, const field::Field& field);

  // Predicts with every step of `steps` not seen yet. The first call starts the filter at
  // the start pose, at the oldest step's begin.
  void add_odometry(const OdometrySteps& steps);
  // A compass sample; the same sample again (same stamp) is ignored.
  void add_compass(const hal::CompassSample& sample);
  // A frame's percepts; the same frame again (same sequence) is ignored.
  void add_percepts(const vision::Percepts& percepts);
  // A paper method's valid fix, as a pose measurement at its capture time. An invalid one
  // is not offered (the method counts its own failures).
  void add_fix(const PoseFix& fix);
  // A paper method's range and bearing of a landmark at a known position, from the robot's
  // centre, with their standard deviations (counted with the fixes).
  void add_range_bearing(hal::Timestamp stamp, const field::Point2& landmark, double range_m, double range_std_m,
                         double bearing_rad, double bearing_std_rad);

  // One omni frame's landmark candidates (use_candidates), each matched as above.
  void add_candidates(const vision::OmniCandidatePercepts& candidates);

  // The wheels turned from `from` to `to` without the robot moving (FusingFilter::
  // discount_travel). The one fusing filter only: with multi_hypothesis nothing changes,
  // and it returns 0, as it does before the filter has started.
  double discount_travel(hal::Timestamp from, hal::Timestamp to) {
    return filter_ && started_ ? filter_->discount_travel(from, to) : 0.0;
  }

  bool started() const { return started_; }
  PoseEstimate estimate() const { return multi_ ? multi_->estimate() : filter_->estimate(); }
  // What turns dead reckoning into the estimate, at stamp(): compose(correction(), the
  // odometry's pose) is the estimate now and, until the next estimate, the best pose a
  // faster task (the motion's) can have without waiting for the filter.
  hal::Pose2 correction() const;
  // The newest odometry step's end: the time of the estimate.
  hal::Timestamp stamp() const { return stamp_; }
  FilterHealth health() const { return multi_ ? multi_->health() : filter_->health(); }
  // The one fusing filter (nullptr with multi_hypothesis), or the hypotheses (nullptr without).
  const FusingFilter* filter() const { return filter_ ? &*filter_ : nullptr; }
  const MultiHypothesisFilter* multi_hypothesis() const { return multi_.get(); }
  // The Ball Blaster EKF, when configured.
  const BallBlasterEkf* ballblaster() const { return ballblaster_ ? &*ballblaster_ : nullptr; }
  const RobotLocalizerCounters& counters() const { return counters_; }

 private:
  void count(MeasurementCounts& c, FilterOutcome outcome);
  template <class M> FilterOutcome update(const M& m) { return multi_ ? multi_->update(m) : filter_->update(m); }

  RobotLocalizerConfig config_;
  std::optional<FusingFilter> filter_;
  std::unique_ptr<MultiHypothesisFilter> multi_;  // about 870 KB: on the heap
  bool started_ = false;
  hal::Timestamp stamp_;
  std::optional<BallBlasterEkf> ballblaster_;
  std::optional<CornerVision> corner_vision_;
  std::array<field::GoalMouth, kMaxGoals> goals_{};
  std::size_t goal_count_ = 0;
  std::array<field::Point2, vision::Percepts::kMaxPoles> poles_{};
  std::size_t pole_count_ = 0;
  struct Code {
    field::Point2 center{};
    double facing_rad = 0.0;
  };
  std::array<Code, 32> codes_{};  // the field's coded landmarks, for use_candidates
  std::size_t code_count_ = 0;
  hal::Timestamp last_candidates_;
  std::uint64_t last_step_ = 0;
  hal::Pose2 odometry_pose_;  // at the newest step seen
  hal::Timestamp last_compass_;
  bool have_compass_ = false;
  std::uint64_t last_frame_ = 0;
  bool have_frame_ = false;
  RobotLocalizerCounters counters_;
};

}  // namespace touchline::localization
