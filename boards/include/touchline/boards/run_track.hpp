#pragma once
// The run's path, for a picture of it (`touchline run --plot`): the world's true pose and
// every compared estimate at regular instants, and the landmarks the camera saw with the
// true pose they were seen from. Kept only when RunOptions::keep_track asks.
//
// The recorder runs on the tick thread after each tick (Robot's monitor), so everything is
// reserved when it is made, from the run's duration: recording allocates nothing, and what
// would not fit is counted, not kept.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "touchline/field/field.hpp"
#include "touchline/field/observation.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/localization/pose_estimate.hpp"
#include "touchline/vision/frame_pipeline.hpp"

namespace touchline::boards {

// One estimator's poses (with covariances), one per sample of the track.
struct MethodTrack {
  std::string name;  // as in LocalizationReport::methods: the acted-on method's first
  std::vector<localization::PoseEstimate> poses;
};

// A landmark in a processed frame.
struct LandmarkSighting {
  double t_s = 0.0;   // the frame's capture time, from the start
  hal::Pose2 from;    // the robot's true pose then
  field::LandmarkKind kind = field::LandmarkKind::goal;  // goal (one of its corners), pole or beacon
  std::uint16_t index = 0;   // in the field's list of that kind
  std::uint8_t post = 0;     // a goal's: 0 its left post's corner, 1 its right (field::goal_mouth)
  bool located = false;      // a floor feature with a distance: `at` is where the frame puts it
  field::Point2 at{};        // from the true pose, with the measured bearing and distance
};

struct RunTrack {
  double interval_s = 0.0;            // between samples
  std::vector<double> t_s;            // each sample's time from the start
  std::vector<hal::Pose2> truth;      // the world's true pose at each sample (empty: no simulated world)
  std::vector<MethodTrack> methods;   // every estimate compared with the truth
  std::vector<LandmarkSighting> sightings;
  std::uint64_t samples_dropped = 0;    // past the reserved room (a run longer than its duration)
  std::uint64_t sightings_dropped = 0;
  bool empty() const { return t_s.empty(); }
};

class TrackRecorder {
 public:
  // At most one frame's sightings are kept per sample interval, and this many sightings a
  // frame on average (a frame of the Ball Blaster field shows at most the four corners of
  // its goals); a busier run counts what it drops.
  static constexpr std::size_t kSightingsPerSample = 6;

  // `methods`: the names of the compared estimates, in the order add_sample() gives them.
  // `has_truth`: whether samples carry the world's pose. Reserves for `duration_s`.
  TrackRecorder(std::span<const std::string> methods, bool has_truth, double interval_s, std::int64_t base_period_us,
                double duration_s);

  // Whether the tick starting at `tick` is a sampling instant.
  bool due(std::uint64_t tick) const { return tick % decimation_ == 0; }

  // One sample: `estimates` in the order of the names given at construction.
  void add_sample(double t_s, const hal::Pose2& truth, std::span<const localization::PoseEstimate> estimates);

  // The landmarks of a processed frame, seen from the true pose `from` at `t_s`; frames
  // closer than the sample interval to the last one kept are skipped. Beacons carry no
  // identity: the one nearest the measured bearing (within 10 degrees) is taken.
  void add_percepts(const vision::Percepts& percepts, double t_s, const hal::Pose2& from, const field::Field& field);

  const RunTrack& track() const { return track_; }

 private:
  RunTrack track_;
  bool has_truth_ = false;
  std::uint64_t decimation_ = 1;
  double last_frame_t_s_ = -1e9;
  void add_sighting(const LandmarkSighting& s);
};

}  // namespace touchline::boards
