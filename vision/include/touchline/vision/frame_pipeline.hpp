#pragma once
// One camera's vision, frame by frame: what the robot's camera task runs on every frame.
// The stages, in order (docs/vision.md, "The frame pipeline"):
//
//   1. the head's pan and tilt at the frame's capture time (HeadHistory), not the latest
//      ones; a frame whose time the history cannot answer is not used (a bearing taken
//      with the wrong angles is worse than none);
//   2. adaptive sampling through the colour table (Ball Blaster 4.3.2), the classes of
//      interest being the ball's, the goals' and the poles' colours;
//   3. the 3x3 same-class filter on the ball's and goals' classes (eqs 17-18), the ball
//      rejected above the horizon and the floor rules (4.4.2);
//   4. the features: the ball, each goal's corners (4.5), each landmark pole (AVBSLS 3.2),
//      the bright spots of infrared beacons (SAURO), each with its bearing from the robot's
//      heading through the lens model and the head's angles, and, for what lies on the
//      floor (the ball, goal corners), its distance.
//
// Every percept carries the frame's sequence number and capture time. What lies on the
// floor (the ball, goal corners) is given in the robot's frame, x ahead, y left, from the
// robot's centre (the camera's mount offset added), so a filter can use it without
// knowing the camera. Poles and beacons have no distance here (the localization methods
// take theirs from F_H, F_V or geometry): their bearings are from the vertical through
// the camera, as the papers measure them.
//
// Set-up allocates every buffer; process() allocates nothing and never throws.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "touchline/hal/camera.hpp"
#include "touchline/hal/camera_model.hpp"
#include "touchline/vision/adaptive_sampling.hpp"
#include "touchline/vision/ball_detector.hpp"
#include "touchline/vision/beacon_detector.hpp"
#include "touchline/vision/class_filter.hpp"
#include "touchline/vision/class_image.hpp"
#include "touchline/vision/colour_table.hpp"
#include "touchline/vision/goal_corners.hpp"
#include "touchline/vision/head_history.hpp"
#include "touchline/vision/pole_detector.hpp"

namespace touchline::vision {

struct PipelineGoal {
  std::size_t field_index = 0;  // in field::Field::goals
  ColourClass colour = kUnknown;
};

struct PipelinePole {
  std::size_t field_index = 0;       // in field::Field::poles
  std::vector<ColourClass> segments;  // bottom to top
};

struct FramePipelineConfig {
  hal::CameraIntrinsics camera;   // the lens as calibrated; frames must have its size
  double camera_height_m = 0.3;   // the optical centre above the floor
  double camera_forward_m = 0.0;  // the camera's foot ahead of the robot's centre
  bool on_head = true;            // false: fixed to the body at fixed_tilt_rad, looking ahead
  double fixed_tilt_rad = 0.0;

  int sampling_step = 4;      // 1 classifies every pixel
  int filter_min_same = 4;    // of the 3x3 neighbourhood (eq 18's threshold)
  ColourClass grass = kUnknown;
  ColourClass wall = kUnknown;
  // The report's floor rules (4.4.2) assume goals at the floor's edge; a field with poles
  // of the goals' colours standing on the carpet would lose its poles' feet to them.
  bool floor_rules = true;

  ColourClass ball = kUnknown;  // kUnknown: no ball
  double ball_radius_m = 0.021;
  int ball_min_pixels = 12;
  std::vector<PipelineGoal> goals;
  int goal_min_pixels = 60;
  std::vector<PipelinePole> poles;
  bool beacons = false;
  BeaconDetectorConfig beacon;
};

enum class FrameOutcome : std::uint8_t {
  processed,
  wrong_format,    // not YUYV, or not the calibrated size
  no_head_angles,  // the head history has nothing at the capture time
};
std::string_view to_string(FrameOutcome outcome);

struct BallSighting {
  bool seen = false;
  bool touches_edge = false;  // cut by the frame: centre and size biased
  bool on_floor = false;      // the ray meets the ball's plane ahead: distance and position valid
  double u = 0.0, v = 0.0, radius_px = 0.0;
  // Left of the robot's heading positive: from the robot's centre when on_floor, else the
  // ray's direction from the camera.
  double bearing_rad = 0.0;
  double distance_m = 0.0;
  double x_m = 0.0, y_m = 0.0;  // in the robot's frame
};

struct FloorPointSighting {  // a feature on the floor: a goal's corner
  bool seen = false;
  bool on_floor = false;     // below the horizon: distance valid
  double u = 0.0, v = 0.0;
  double bearing_rad = 0.0;  // as the ball's: from the robot's centre when on_floor
  double distance_m = 0.0;
};

struct GoalSighting {
  std::uint8_t field_index = 0;
  int pixels = 0;
  double bearing_rad = 0.0;  // of the goal pixels' mean, from the camera
  FloorPointSighting left, right;
};

struct PoleSighting {
  std::uint8_t field_index = 0;
  PoleObservation observation;  // box, the five points, F_H, F_V, completeness
  double bearing_rad = 0.0;     // of the centre (complete) or the box's middle column
};

struct BeaconSighting {
  BeaconSpot spot;
  double bearing_rad = 0.0;
  double elevation_rad = 0.0;  // above the horizontal, from the camera
};

// The window the head's pan rate at a frame's capture is taken over (about an exposure).
inline constexpr hal::Duration kPanRateWindow = std::chrono::milliseconds(20);

struct Percepts {
  static constexpr std::size_t kMaxGoals = 4;
  static constexpr std::size_t kMaxPoles = 8;
  static constexpr std::size_t kMaxBeacons = 8;

  std::uint64_t sequence = 0;
  hal::Timestamp capture_time{};
  FrameOutcome outcome = FrameOutcome::wrong_format;
  HeadAngles head;  // the angles the bearings were taken with
  double head_pan_rate_rad_s = 0.0;  // over kPanRateWindow before the capture; 0 without a head history
  std::uint32_t classified_pixels = 0;

  BallSighting ball;
  std::array<GoalSighting, kMaxGoals> goals{};
  std::uint8_t goal_count = 0;
  std::array<PoleSighting, kMaxPoles> poles{};
  std::uint8_t pole_count = 0;
  std::array<BeaconSighting, kMaxBeacons> beacons{};
  std::uint8_t beacon_count = 0;
};

// Counts over the frames seen, for the run's summary and the camera's health.
struct PipelineCounters {
  std::uint64_t frames = 0;
  std::uint64_t processed = 0;
  std::uint64_t wrong_format = 0;
  std::uint64_t no_head_angles = 0;
  std::uint64_t ball_seen = 0;
  std::uint64_t goals_seen = 0;     // goal sightings, all goals
  std::uint64_t corners_occluded = 0;  // goal corners refused: something stood in front of the post
  std::uint64_t poles_seen = 0;     // pole sightings (complete or not)
  std::uint64_t poles_complete = 0;
  std::uint64_t beacons_seen = 0;   // spots
};

class FramePipeline {
 public:
  // Throws std::invalid_argument for a configuration that cannot work (an empty frame
  // size, more goals or poles than a Percepts holds, a pole without segments, a sampling
  // step outside 1..16).
  FramePipeline(ColourTable table, FramePipelineConfig config);
  ~FramePipeline();
  FramePipeline(const FramePipeline&) = delete;
  FramePipeline& operator=(const FramePipeline&) = delete;

  // One frame. `head` is the head's history (nullptr for a camera not on a head, or to
  // use `head_now` as is); with a history the angles are the ones at the capture time.
  void process(const hal::FrameView& frame, const HeadHistory* head, Percepts& out);
  // The same with the angles given (tests, tools, a camera without a history).
  void process(const hal::FrameView& frame, HeadAngles head, Percepts& out);

  const PipelineCounters& counters() const { return counters_; }
  const FramePipelineConfig& config() const { return config_; }
  const ColourTable& table() const { return table_; }
  // The last processed frame's filtered class image (for tools and tests).
  const ClassImage& class_image() const { return clean_; }

 private:
  void run(const hal::FrameView& frame, HeadAngles head, Percepts& out);
  FloorPointSighting floor_point(const GoalCorner& corner, HeadAngles head) const;
  double bearing_of(double u, double v, HeadAngles head) const;

  ColourTable table_;
  FramePipelineConfig config_;
  ClassMask filtered_{};  // ball and goals: the 3x3 filter's classes
  AdaptiveSampler sampler_;
  ClassImage sampled_, clean_;
  BallDetector ball_;
  std::unique_ptr<FloorRules> floor_rules_;  // when grass and goals are known
  std::vector<std::unique_ptr<PoleDetector>> poles_;
  std::unique_ptr<BeaconDetector> beacons_;
  std::array<BeaconSpot, Percepts::kMaxBeacons> spots_{};
  PipelineCounters counters_;
};

}  // namespace touchline::vision
