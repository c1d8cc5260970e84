#pragma once
// A running robot: the devices of a board, built by the registry's factories, and the
// tasks of its schedule on the executive, in virtual or real time. run_robot() plays one
// match and returns what happened, measured against the simulated world's truth.

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "touchline/boards/board.hpp"
#include "touchline/boards/run_track.hpp"
#include "touchline/control/route.hpp"
#include "touchline/executive/realtime.hpp"
#include "touchline/executive/stop_request.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/mocks/sim_world.hpp"

namespace touchline::recording {
class ReplaySession;
}

namespace touchline::boards {

// A task the schedule of a board may name, and the devices it needs.
struct TaskInfo {
  std::string name;
  std::vector<std::string> needs_devices;      // every one of these
  std::vector<std::string> needs_any_device;   // at least one of these, if not empty
  bool required = false;
  // May run in a thread of its own: it commands no actuator and shares no device with a
  // task of another group (devices are used from one thread; actuator commands must come
  // at their release time, which only the tick thread keeps exactly).
  bool own_thread_ok = false;
  std::string help;
};
const std::vector<TaskInfo>& task_catalog();

// The robot could not run: a device failed to configure or start.
class RunError : public std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct RunOptions {
  double duration_s = 60.0;
  std::uint64_t seed = 1;
  bool realtime = false;  // pace on the real clock even when everything is simulated
  executive::RealtimeSetup realtime_setup;  // priorities, locked memory, CPU (real clock only)
  // Called now and then with the fraction done (0..1); for a progress bar.
  std::function<void(double)> progress;
  // Keep the run's track (RunSummary::track) for a plot: a sample every track_interval_s,
  // its room reserved for duration_s at the start.
  bool keep_track = false;
  double track_interval_s = 0.1;
  // The route to drive instead of the board's (--path; boards/route_file.hpp).
  std::optional<control::Route> route;
  // --record: every device's calls go into this log (docs/log-format.md); empty: none.
  std::string record_file;
  // A replay (replay_robot()): the devices answer from this session's log, in virtual
  // time, with no simulated world.
  recording::ReplaySession* replay = nullptr;
  // Looked at before every tick: once requested (a SIGTERM's handler), the robot stops
  // safely (wheels to zero, the head holds) and the run ends with its summary.
  const executive::StopRequest* stop_request = nullptr;
};

struct TaskReport {
  std::string name;
  std::uint32_t divisor = 0;
  std::uint32_t offset = 0;
  std::int64_t period_us = 0;
  double rate_hz = 0.0;  // achieved: 1 / period (15 Hz asked of a 5 ms tick gives 15.38 Hz at divisor 13)
  std::string thread;    // tick or own
  std::string overrun_policy;
  std::uint64_t releases = 0;
  std::uint64_t overruns = 0;
  std::uint64_t skipped_releases = 0;
  std::uint64_t over_budget = 0;
  std::int64_t budget_us = 0;
  double exec_us_mean = 0.0;
  double exec_us_max = 0.0;
  double start_latency_p99_us = 0.0;  // real clock: release to start, 99th percentile
  double start_latency_max_us = 0.0;
  // Execution-time histogram: counts in buckets whose upper bounds are exec_histogram_upper_us.
  std::vector<std::uint64_t> exec_histogram;
  std::vector<double> exec_histogram_upper_us;
};

struct LatencyReport {
  std::uint64_t samples = 0;  // one per tick on the real clock; none in virtual time
  double p50_us = 0.0;
  double p99_us = 0.0;
  double max_us = 0.0;
  double mean_us = 0.0;
};

struct DeviceReport {
  std::string role;
  std::string backend;
  std::string kind;
  std::string health;  // ok / degraded / failed
  std::uint64_t operations = 0;
  std::uint64_t errors = 0;
  std::uint64_t timeouts = 0;
  std::string last_error;
};

// A device's health changing during the run (ok, degraded, failed), with the error that
// changed it. Watched after every tick in virtual time; on the real clock a device may be
// in use on a task group's own thread, and only its state at the end is reported.
struct HealthEvent {
  double t_s = 0.0;  // from the start: the release of the tick in which it changed
  std::string role;
  std::string from;
  std::string to;
  std::string message;  // the last error then ("" when it came back to ok with none)
};

// One estimator against the simulated world's truth, at the instants it published.
struct MethodScore {
  std::string name;  // "fused", "odometry", ...
  std::uint64_t samples = 0;
  double position_rmse_m = 0.0;
  double position_error_max_m = 0.0;
  double heading_rmse_deg = 0.0;
  double within_10cm = 0.0;  // share of samples
  double within_30cm = 0.0;
  std::uint64_t nees_samples = 0;  // samples with a regular covariance
  double nees_mean = 0.0;          // 3 for a consistent estimator
  double nees_within_95 = 0.0;     // 0.95 for a consistent estimator
  std::uint64_t fixes = 0;         // measurements it accepted (0 for dead reckoning); a paper method's valid fixes
  std::uint64_t offered = 0;       // a compared method's: measurements it was given; a paper method's attempts
  // The AVBSLS paper's measure, on a field with a grid: the share of estimates in the
  // truth's 30 cm block.
  std::optional<double> correct_block_rate;
  std::optional<double> centred_block_rate;  // within half a block of the truth in x and y
  // At the route's stops, standing and settled (the second half of each stop): the
  // SanBot paper's Table 2 measures and the SAURO paper's Table 1 measure, each stop
  // weighing the same (localization/stop_error_statistics.hpp). Absent without stops.
  struct AtStops {
    std::uint64_t stops = 0;  // stops measured
    double mean_abs_dx_m = 0.0;
    double mean_abs_dy_m = 0.0;
    double mean_abs_dheading_deg = 0.0;
    double mean_position_error_m = 0.0;
  };
  std::optional<AtStops> at_stops;
  // The SAURO paper's measure (sec. 3): the share of its three-landmark fixes whose
  // ellipse (semi-axes the fix's standard deviations in x and y) holds the true position.
  std::optional<double> ellipse_coverage;
  // The ERSOW method's static fixes (its Table III measure: at_stops, restricted to
  // [localization] ersow_static_area): how many there were.
  std::optional<std::uint64_t> static_fixes;
  // The ERSOW method's naming of the omni camera's L corners (localization/ersow_method.hpp).
  struct CornerMatching {
    std::uint64_t frames = 0, seen = 0, matched = 0, ambiguous = 0, unmatched = 0, frames_with_pair = 0;
  };
  std::optional<CornerMatching> corner_matching;
};

// What the fusing filter of method "fused" took in and made of it.
struct FusedReport {
  bool enabled = false;
  std::uint64_t odometry_steps = 0;
  std::uint64_t odometry_steps_lost = 0;
  std::uint64_t frames = 0;
  std::uint64_t frames_missed = 0;  // percepts overwritten before the task read them
  std::uint64_t compass_offered = 0, compass_accepted = 0;
  std::uint64_t goal_corners_offered = 0, goal_corners_accepted = 0;
  std::uint64_t poles_offered = 0, poles_accepted = 0;  // whole poles' bearings
  std::uint64_t fixes_offered = 0, fixes_accepted = 0;  // paper methods' pose fixes ([localization] fuse)
  std::uint64_t candidates_offered = 0, candidates_accepted = 0;  // omni candidates as code bearings
  std::uint64_t gated = 0;    // rejected by the Mahalanobis gate
  std::uint64_t late = 0;     // applied at their capture time, in the history
  std::uint64_t too_old = 0;  // older than the history
  std::uint64_t widened = 0;  // [localization] widen_after_gated: times the covariance was widened
  std::uint64_t stalls_discounted = 0;    // stalls whose travel the filter took back
  double travel_discounted_m = 0.0;       // the travel it took back
  // Method multi_hypothesis: the hypotheses at the end, how many were started from fixes,
  // merged and pruned, the best one's validity, and the goal-pair fixes.
  bool multi_hypothesis = false;
  std::uint64_t hypotheses = 0, spawned = 0, merged = 0, pruned = 0;
  double validity = 0.0;
  std::uint64_t goal_pair_fixes_offered = 0, goal_pair_fixes_accepted = 0;
  std::string health;
  std::string health_message;
};

struct LocalizationReport {
  std::string method;
  // The estimate the robot acts on (the method's), against the truth.
  std::uint64_t samples = 0;  // estimates compared with the truth
  double position_rmse_m = 0.0;
  double position_error_max_m = 0.0;
  double heading_rmse_deg = 0.0;
  double within_10cm = 0.0;
  double within_30cm = 0.0;
  double nees_mean = 0.0;
  double nees_within_95 = 0.0;
  double final_sigma_x_m = 0.0;  // the estimate's own uncertainty at the end
  double final_sigma_y_m = 0.0;
  std::vector<MethodScore> methods;  // the method's first, then the others it is compared with
  FusedReport fused;
};

// The camera task's vision: frames, what was found, and (on a simulated camera) the ball
// against the world's truth at each frame's capture time.
struct VisionReport {
  bool enabled = false;  // the board has a camera task
  std::uint64_t frames = 0;
  std::uint64_t processed = 0;
  std::uint64_t wrong_format = 0;
  std::uint64_t no_head_angles = 0;  // frames older or newer than the head history
  std::uint64_t ball_seen = 0;
  std::uint64_t goals_seen = 0;
  std::uint64_t corners_occluded = 0;  // goal corners refused: a robot stood in front of the post
  std::uint64_t poles_seen = 0;
  std::uint64_t poles_complete = 0;
  std::uint64_t beacons_seen = 0;
  bool scored = false;                   // a simulated camera: the rest is measured
  std::uint64_t ball_in_view = 0;        // processed frames with the whole ball in view
  std::uint64_t ball_found_in_view = 0;
  std::uint64_t ball_seen_out_of_view = 0;  // a ball reported with no part of it in the frame
  std::uint64_t ball_blurred = 0;  // in view, but smeared by the head's sweep over more than its radius
  double ball_bearing_rmse_deg = 0.0;    // from the robot's centre
  double ball_distance_rel_rmse = 0.0;   // relative to the true distance
  double head_angle_rmse_deg = 0.0;      // the head's angles the percepts used, against the true ones at capture
};

// The omni camera task's L corners (vision/omni_l_corners.hpp), against the world.
struct OmniVisionReport {
  bool enabled = false;  // the board has an omni_camera task
  std::uint64_t frames = 0;
  std::uint64_t processed = 0;
  std::uint64_t corners = 0;          // L corners reported, all frames
  bool scored = false;                // a simulated world: the rest is measured
  std::uint64_t field_corners_in_view = 0;  // the field's [[corners]] inside the floor view's reach, per frame
  std::uint64_t field_corners_found = 0;    // of them, with a reported corner within 10 cm
  double corner_pixel_rmse_px = 0.0;  // those found, their pixel against the true one (per coordinate)
  double corner_floor_rmse_m = 0.0;   // and their floor point against the true one
};

// The coded landmarks the front camera read (SanBot's front_camera task): a code is input
// from the outside world (another team can hold one up), so each one refused is counted
// where it was refused: by the reader's payload checks (format, checksum, a pose on the
// field, a plausible size), then by the sanbot method's map (not the field's landmark of
// its id). A copy of a real code held elsewhere passes both; the fused filter's gate
// (LocalizationReport fused.gated) is what refuses its fix.
struct CodeReport {
  bool enabled = false;            // the board has a front_camera task
  std::uint64_t frames = 0;        // frames the task read codes in
  std::uint64_t decoded = 0;       // QR symbols decoded
  std::uint64_t accepted = 0;      // payloads that passed the reader's checks
  std::map<std::string, std::uint64_t> rejected;  // by the reader, by vision::PayloadError name (those that came)
  std::uint64_t not_on_map = 0;    // of the accepted, refused by the sanbot method's map
};

// The route the motion task drove, and where the robot truly stood at its stops.
struct RouteReport {
  bool enabled = false;  // the board has a motion task
  std::string source;    // "[motion] path" or the route file
  std::uint64_t waypoints = 0;
  std::uint64_t stop_waypoints = 0;  // waypoints that are stops
  bool loop = true;
  bool finished = false;             // an open route driven to its end
  std::uint64_t stops_made = 0;      // arrivals at stops
  std::uint64_t stops_measured = 0;  // of them, held into their second half
  std::uint64_t landmark_turns = 0;  // turns toward an omni candidate ([motion] turn_to_landmarks_deg)
  // The truth, settled at each stop, against the stop's waypoint: the distance (the mean
  // over stops of each stop's mean, and the worst stop), and the heading where one is set.
  double stop_position_error_mean_m = 0.0;
  double stop_position_error_max_m = 0.0;
  double stop_heading_error_max_deg = 0.0;
  // Each waypoint with a stop time, in route order, over its visits (a looped route visits
  // each once a lap): where the robot truly stood against it, and the error of the
  // estimate the robot acts on there (SAURO's Table 1 row by row).
  struct Stop {
    std::uint64_t waypoint = 0;  // 1-based, in route order
    double x_m = 0.0, y_m = 0.0;
    std::optional<double> heading_deg;
    double stop_s = 0.0;
    std::uint64_t visits = 0;    // measured
    double truth_error_m = 0.0;  // the truth from the waypoint
    double abs_dx_m = 0.0, abs_dy_m = 0.0, abs_dheading_deg = 0.0, position_error_m = 0.0;  // the estimate's
    // Each paper method's own fixes there (those of frames exposed after the robot settled).
    struct Method {
      std::string name;
      std::uint64_t visits = 0;  // with a fix
      double abs_dx_m = 0.0, abs_dy_m = 0.0, position_error_m = 0.0;
    };
    std::vector<Method> methods;
  };
  std::vector<Stop> stops;
};

// The strategy task's match: goals, and how it spent its time.
struct StrategyReport {
  bool enabled = false;  // the board has a strategy task
  std::string kind;
  std::string attack_goal;
  std::string planner;          // straight or potential_field
  std::uint64_t goals = 0;      // the world's: the ball wholly in the attacked goal
  std::uint64_t own_goals = 0;  // in any other goal
  double seconds_per_goal = 0.0;  // the duration over the goals (0 without one)
  std::vector<double> goal_times_s;  // since the start, into the attacked goal
  std::uint64_t balls_taken = 0;     // the roller took the ball
  std::uint64_t balls_lost = 0;      // out of the roller other than at the goal
  std::uint64_t goals_believed = 0;  // the strategy lost the ball at the goal line (GOAL GESTURE)
  std::uint64_t obstacle_stops = 0;  // the sonar stopped it
  std::uint64_t timeouts = 0;        // a state lasted too long
  std::uint64_t stalls = 0;          // the wheels turned and the sonar's view did not come nearer
  std::uint64_t stalls_held = 0;     // ground truth: of those, the body was held in the window
  std::uint64_t no_progress = 0;     // the potential field came no nearer its target for 3 s: a detour
  struct State {
    std::string name;
    std::uint64_t entered = 0;
    double seconds = 0.0;
  };
  std::vector<State> states;  // in the state machine's order
  std::string final_state;
};

// --record: what went into the log.
struct RecordingReport {
  bool enabled = false;
  std::string file;
  std::uint64_t records = 0;
  std::uint64_t stored_bytes = 0;  // args and results as stored, frames compressed
  std::uint64_t frames = 0;
  std::uint64_t frame_raw_bytes = 0;
  std::uint64_t frame_stored_bytes = 0;
  std::uint64_t dropped = 0;  // real clock: records lost to a full queue (a replay then diverges)
  std::uint64_t waits = 0;    // virtual time: the control loop waited for the writer
};

// `touchline replay`: the log and whether the run it recorded came out again.
struct ReplayReport {
  bool enabled = false;
  std::string log;
  bool log_complete = true;  // false: a killed run's log, replayed as far as it goes
  std::string recorded_trace_hash;
  bool trace_hash_matches = false;
  std::string divergence;  // the first call that was not the recorded one; empty: none
};

struct RunSummary {
  std::string touchline_version;
  std::string board;
  std::uint64_t seed = 0;
  std::string time_mode;  // "virtual" or "real"
  double duration_s = 0.0;
  double wall_time_s = 0.0;

  std::int64_t base_period_us = 0;
  std::uint64_t ticks = 0;
  std::uint64_t overruns = 0;
  std::uint64_t slips = 0;
  std::uint64_t hyperperiod_ticks = 0;
  double utilization = 0.0;  // measured: share of time spent in tasks
  double budget_utilization = 0.0;  // declared budgets over periods
  LatencyReport wakeup_latency;
  std::vector<TaskReport> tasks;  // in execution order
  std::vector<std::string> realtime_warnings;
  bool stopped_by_overrun = false;  // a task with policy `stop` overran: the run ended early
  std::string stopped_task;
  std::uint64_t stopped_at_tick = 0;
  // A StopRequest (SIGTERM, SIGINT) ended the run early, safely, before tick stopped_at_tick.
  bool stopped_on_request = false;
  int stop_signal = 0;               // the request's cause: the signal's number (touchline run's)
  double stop_latency_ms = 0.0;      // from the request to the safe stop's last command

  LocalizationReport localization;
  std::vector<DeviceReport> devices;  // by role
  std::vector<HealthEvent> health_events;  // in time order; virtual time only
  std::uint64_t health_events_dropped = 0;  // beyond the room reserved at the start
  double distance_driven_m = 0.0;     // ground truth
  std::uint64_t laps = 0;
  RouteReport route;
  std::uint64_t wall_contacts = 0;
  double robot_contact_s = 0.0;      // ground truth: the body held by another robot
  std::uint64_t world_history_misses = 0;  // reads older than the world's history (should be 0)
  double ball_held_s = 0.0;          // the ball_held channel active (the ball_held ball sensors)
  double reverse_collision_s = 0.0;  // a reverse_collision ball sensor active (0 without one)
  double lift_off_s = 0.0;           // a lift_off ball sensor active (0 without one)
  VisionReport vision;
  OmniVisionReport omni_vision;
  CodeReport front_codes;
  StrategyReport strategy;
  RecordingReport recording;
  ReplayReport replay;

  std::string trace_hash;

  RunTrack track;  // with RunOptions::keep_track; not in the JSON
};

// A robot assembled from a board, for callers that drive the ticks themselves (tests
// that count allocations in steady state). run_robot() is start(), run_ticks() until
// the duration, finish().
class Robot {
 public:
  // Builds the world, the devices and the schedule. Throws RunError.
  Robot(const Board& board, const RunOptions& options);
  ~Robot();
  Robot(const Robot&) = delete;
  Robot& operator=(const Robot&) = delete;

  // Configures and starts every device and loads the schedule. Throws RunError.
  void start();
  // Runs n base ticks; false when an overrun with policy `stop` ended the run.
  bool run_ticks(std::uint64_t n);
  // Stops the devices and the threads, and scores the run.
  RunSummary finish(double wall_time_s);
  std::uint64_t ticks_for(double duration_s) const;

  // What the simulated camera `role` sees with the robot at `robot` and the head at
  // (pan, tilt), without noise: RGB rows into `rgb`; returns (width, height). Throws
  // RunError when the role is not a simulated camera of the board.
  std::array<std::uint32_t, 2> render_view(const std::string& role, const hal::Pose2& robot, double pan_rad,
                                           double tilt_rad, std::vector<std::uint8_t>& rgb) const;

  // The simulated world's truth now; nullopt for a board without simulated devices.
  std::optional<mocks::SimWorldState> world_state() const;
  // The estimate the robot acts on, as last published; nullopt before the first. Between
  // run_ticks() calls in virtual time (on the real clock a task thread may be writing it).
  std::optional<localization::PoseEstimate> estimate() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

// Plays one match. Throws RunError when a device cannot be configured or started.
RunSummary run_robot(const Board& board, const RunOptions& options);

struct ReplayOptions {
  std::function<void(double)> progress;
};
// Runs the robot's software again on a log's inputs (`touchline replay`): the board and
// the files it named come from the log, the devices answer from its records. Throws
// recording::LogError for a file that is not a log it can replay, BoardError or
// RunError as run_robot() does.
RunSummary replay_robot(const std::string& log_file, const ReplayOptions& options = {});

// The summary as the JSON object of `touchline run --summary`.
std::string summary_json(const RunSummary& summary);
// The summary as a few lines for people.
std::string summary_text(const RunSummary& summary);
// "SIGTERM" for 15 (RunSummary::stop_signal); empty for 0.
std::string signal_name(int signal);

}  // namespace touchline::boards
