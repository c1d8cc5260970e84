// A robot from a board: devices from the registry, the skeleton's tasks on the executive,
// and the ground-truth monitor that scores localization against the simulated world.

#include "touchline/boards/robot.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <numbers>

#include "touchline/behaviour/ball_blaster_strategy.hpp"
#include "touchline/behaviour/landmark_search.hpp"
#include "touchline/boards/ball_sensors.hpp"
#include "touchline/boards/drive_geometry.hpp"
#include "touchline/boards/registry.hpp"
#include "recorded_run.hpp"
#include "touchline/boards/world_config.hpp"
#include "paper_methods.hpp"
#include "touchline/control/path_follower.hpp"
#include "touchline/drivers/monotonic_clock.hpp"
#include "touchline/executive/executive.hpp"
#include "touchline/executive/logical_clock.hpp"
#include "touchline/executive/virtual_clock.hpp"
#include "touchline/hal/camera.hpp"
#include "touchline/hal/compass.hpp"
#include "touchline/hal/digital_io.hpp"
#include "touchline/hal/hash_append.hpp"
#include "touchline/hal/pan_tilt.hpp"
#include "touchline/hal/range_sensor.hpp"
#include "touchline/hal/wheel_drive.hpp"
#include "touchline/localization/error_statistics.hpp"
#include "touchline/localization/odometry_steps.hpp"
#include "touchline/localization/robot_localizer.hpp"
#include "touchline/localization/stop_error_statistics.hpp"
#include "touchline/localization/wheel_odometry.hpp"
#include "touchline/mocks/sim_camera.hpp"
#include "touchline/mocks/sim_world.hpp"
#include "touchline/version.hpp"
#include "touchline/vision/frame_pipeline.hpp"
#include "touchline/vision/head_history.hpp"
#include "touchline/vision/omni_candidates.hpp"
#include "touchline/vision/omni_l_corners.hpp"
#include "touchline/vision/qr_landmark.hpp"
#include "touchline/boards/omni_camera.hpp"
#include "touchline/localization/ersow_method.hpp"
#include "touchline/localization/sanbot_method.hpp"
#include "ersow_config.hpp"
#include "touchline/boards/localization_config.hpp"
#include "touchline/boards/strategy_config.hpp"
#include "touchline/boards/vision_config.hpp"

// Channel values are hashed into the trace through hash_append, found by argument-dependent
// lookup in the value's namespace.
namespace touchline::vision {
// What the percepts say, not every byte of them.
template <class H> void hash_append(H& h, const Percepts& p) {
  hash_append(h, p.sequence);
  hash_append(h, static_cast<std::uint32_t>(p.outcome));
  hash_append(h, p.classified_pixels);
  hash_append(h, p.ball.u);
  hash_append(h, p.ball.v);
  hash_append(h, static_cast<std::uint32_t>(p.goal_count));
  hash_append(h, static_cast<std::uint32_t>(p.pole_count));
  hash_append(h, static_cast<std::uint32_t>(p.beacon_count));
}
// The head's states travel in full (the camera task interpolates in them); the head_state
// channel hashes each one.
// The omni camera's corners: which frame, and where each corner is.
template <class H> void hash_append(H& h, const OmniPercepts& p) {
  hash_append(h, p.sequence);
  hash_append(h, p.processed);
  hash_append(h, static_cast<std::uint64_t>(p.corner_count));
  for (std::size_t i = 0; i < p.corner_count; ++i) {
    hash_append(h, p.corners[i].pixel[0]);
    hash_append(h, p.corners[i].pixel[1]);
  }
}
// The omni camera's landmark candidates: which frame, and each one's bearing.
template <class H> void hash_append(H& h, const OmniCandidatePercepts& p) {
  hash_append(h, p.capture_time);
  hash_append(h, p.processed);
  hash_append(h, static_cast<std::uint64_t>(p.count));
  for (std::size_t i = 0; i < p.count; ++i) hash_append(h, p.candidates[i].bearing_rad);
}
// The front camera's codes: which frame, and each code's id and corners.
template <class H> void hash_append(H& h, const FrontCodePercepts& p) {
  hash_append(h, p.capture_time);
  hash_append(h, static_cast<std::uint64_t>(p.count));
  for (std::size_t i = 0; i < p.count; ++i) {
    hash_append(h, static_cast<std::int64_t>(p.codes[i].payload.id));
    for (const auto& c : p.codes[i].corners) {
      hash_append(h, c[0]);
      hash_append(h, c[1]);
    }
  }
}
template <class H> void hash_append(H& h, const HeadHistory& history) {
  hash_append(h, static_cast<std::uint64_t>(history.size()));
  hash_append(h, history.out_of_order());
}
}  // namespace touchline::vision

namespace touchline::behaviour {
template <class H> void hash_append(H& h, const HeadRequest& r) {
  hash_append(h, static_cast<std::uint32_t>(r.mode));
  hash_append(h, r.pan_rad);
  hash_append(h, r.tilt_rad);
}
template <class H> void hash_append(H& h, const Stall& s) {
  hash_append(h, s.number);
  hash_append(h, s.from);
  hash_append(h, s.to);
  hash_append(h, s.wheel_travel_m);
}
}  // namespace touchline::behaviour

namespace touchline::localization {
// The steps travel in full (the localization task predicts with each one it has not
// seen); the trace hashes the newest.
template <class H> void hash_append(H& h, const OdometrySteps& steps) {
  hash_append(h, steps.closed());
  if (steps.size() == 0) return;
  const auto& u = steps[steps.size() - 1].increment;
  hash_append(h, u.dx_m);
  hash_append(h, u.dy_m);
  hash_append(h, u.dtheta_rad);
}
// A paper method's fix: what it decided and where it put the robot.
template <class H> void hash_append(H& h, const PoseFix& f) {
  hash_append(h, static_cast<std::uint32_t>(f.status));
  hash_append(h, f.estimate);
  hash_append(h, f.stamp);
}
}  // namespace touchline::localization

namespace touchline::boards {

namespace {
// The head's state read: two servo replies on a 1 Mbps line with the factory return
// delay (500 us) and a USB adapter's latency fit in well under this.
constexpr auto kHeadReadTimeout = std::chrono::milliseconds(10);
// A stall is scored as truly held when the body was held this near the instant it was found.
constexpr auto kHeldSlack = std::chrono::milliseconds(20);
}  // namespace

const std::vector<TaskInfo>& task_catalog() {
  static const std::vector<TaskInfo> catalog = {
      {"odometry", {"drive"}, {}, true, false, "reads the wheel encoders and integrates the pose"},
      {"motion", {"drive"}, {}, false, false, "follows the [motion] path by pure pursuit on the odometry pose, corrected by the fused estimate when "
       "[localization] method = \"fused\""},
      {"wheels", {"drive"}, {}, false, false,
       "runs the drive's wheel-speed loops (a drive with loop = \"pid\" or the pid backend), in the fast rate group"},
      {"localization", {}, {}, true, true,
       "publishes the pose estimate by the [localization] method: odometry alone, or the fusing filter of the "
       "odometry's steps, the compass and the camera's goal corners"},
      {"compass", {"compass"}, {}, false, true, "reads the compass"},
      {"sensors", {}, {"ball_sensors", "sonar"}, false, false, "reads ball sensors (driving the roller) and sonar"},
      {"head", {"pan_tilt"}, {}, false, false,
       "sweeps the pan/tilt head across its pan range, or points it where the strategy task asks"},
      {"strategy", {"drive"}, {}, false, false,
       "plays by [strategy] (the Ball Blaster state machine) instead of the motion task's path: finds the ball with "
       "the head camera, takes it with the roller, scores; steers by the pose the motion task would"},
      {"camera", {"head_camera"}, {}, false, true,
       "runs the vision pipeline ([vision]) on each head-camera frame and publishes the percepts, stamped with the "
       "capture time, bearings taken with the head's angles at that time"},
      {"omni_camera", {"omni_camera"}, {}, false, true,
       "finds the field's L corners in each omni-camera frame (classified by the [vision] colour table onto a floor "
       "view) and publishes their pixels, radii and bearings, stamped with the capture time: the ERSOW method's "
       "input ([localization] compare = [\"ersow\"])"},
      {"omni_candidates", {"omni_camera"}, {}, false, true,
       "finds landmark candidates in each omni-camera frame (the SanBot paper's unrolled ring, sec. 4.3) and "
       "publishes their bearings, stamped with the capture time"},
      {"front_camera", {"front_camera"}, {}, false, true,
       "reads the QR-code landmarks in the front camera, in the column of the nearest omni candidate within "
       "[vision] front_read_within_deg of the heading, while the robot stands still (SanBot sec. 4.4): the sanbot "
       "method's input ([localization] compare = [\"sanbot\"])"},
  };
  return catalog;
}

namespace {

using executive::Executive;
using executive::TickContext;
using localization::PoseEstimate;

template <class T>
T* as(std::map<std::string, std::unique_ptr<hal::Device>>& devices, const std::string& role) {
  auto it = devices.find(role);
  if (it == devices.end()) return nullptr;
  if (auto* d = dynamic_cast<T*>(it->second.get())) return d;
  // Under --record, a simulated backend (for the monitor) is inside its recording device.
  return dynamic_cast<T*>(recorded_backend(it->second.get()));
}

struct Truth {
  localization::ErrorStatistics estimate;  // the estimate the robot acts on
  localization::ErrorStatistics odometry;  // dead reckoning, when the estimate is something else
  localization::ErrorStatistics ballblaster;  // the Ball Blaster EKF, when compared
  // The same, settled at the route's stops; and the truth there against the waypoint.
  localization::StopErrorStatistics estimate_at_stops, odometry_at_stops, ballblaster_at_stops;
  localization::StopErrorStatistics truth_at_stops;
  // The same two, waypoint by waypoint (sized to the route before the run).
  std::vector<localization::StopErrorStatistics> truth_by_waypoint, estimate_by_waypoint;
  double distance = 0.0;
  hal::Pose2 last;
  bool have_last = false;
  std::uint64_t ball_held_ticks = 0;
  std::uint64_t stalls_seen = 0;  // the strategy's stalls, scored against the world
  std::uint64_t stalls_held = 0;  // ... in whose window the body was truly held
  std::uint64_t reverse_collision_ticks = 0;
  std::uint64_t lift_off_ticks = 0;
  // The camera's percepts against the world at their capture time.
  std::uint64_t ball_in_view = 0;           // frames processed with the ball in view
  std::uint64_t ball_found_in_view = 0;
  std::uint64_t ball_seen_out_of_view = 0;  // false positives
  std::uint64_t ball_blurred = 0;           // in view but smeared by the head's sweep
  std::uint64_t ball_scored = 0;            // found, on the floor, and compared
  double ball_bearing_sq_sum = 0.0;
  double ball_distance_rel_sq_sum = 0.0;
  std::uint64_t head_scored = 0;  // the head's angles the percepts used, against the true ones
  double head_sq_sum = 0.0;
};

}  // namespace

class Robot::Impl {
 public:
  Impl(const Board& board, const RunOptions& options) : board_(board), options_(options) {
    // A replay runs in virtual time whatever the board's devices were.
    realtime_ = options.replay == nullptr && (options.realtime || !board.all_simulated());
    if (realtime_) {
      clock_ = std::make_unique<drivers::MonotonicClock>();
    } else {
      clock_ = std::make_unique<executive::VirtualClock>();
    }
    // Simulated devices read the release time of the group that calls them, so that a
    // real-time run reads the world exactly as a virtual one does.
    device_clock_ = std::make_unique<executive::LogicalClock>(*clock_);
    build_world();
    build_devices();
    exec_ = std::make_unique<Executive>(
        executive::ExecutiveConfig{std::chrono::microseconds(board.base_period_us), options.realtime_setup}, *clock_);
    build_tasks();
  }

  ~Impl() { exec_->shutdown(); }

  void start() {
    // Tick 0, the world's start and the devices' start are one instant; on the real clock a
    // little ahead, so that set-up does not eat into the first periods.
    const hal::Timestamp t0 = realtime_ ? clock_->now() + std::chrono::milliseconds(20) : clock_->now();
    if (world_) world_->set_start(t0);
    exec_->set_start_time(t0);
    start_time_ = t0;
    begin_recording_or_replay(recorder_.get(), options_.replay, t0);
    {
      const executive::LogicalTimeScope at_start(t0);
      start_devices();
    }
    exec_->load();
  }

  // Prints the overruns the tick thread noted (between chunks of ticks, never on it).
  void drain_overrun_log() {
    for (std::size_t i = 0; i < overrun_log_count_; ++i) {
      const auto& n = overrun_log_[i];
      std::fprintf(stderr, "touchline: overrun: task '%s' missed its deadline at tick %llu (%llu so far)\n", n.task,
                   static_cast<unsigned long long>(n.tick), static_cast<unsigned long long>(n.count));
    }
    if (overrun_log_lost_ > 0) {
      std::fprintf(stderr, "touchline: overrun: %llu more reports not shown\n",
                   static_cast<unsigned long long>(overrun_log_lost_));
    }
    overrun_log_count_ = 0;
    overrun_log_lost_ = 0;
  }

  bool run_ticks(std::uint64_t n) {
    const bool going = exec_->run_ticks(n);
    drain_overrun_log();
    return going;
  }

  RunSummary finish(double wall_s) {
    exec_->shutdown();
    stop_devices();
    RunSummary s = summarize(wall_s);
    if (recorder_) finish_recording(*recorder_, s);
    return s;
  }

  std::array<std::uint32_t, 2> render_view(const std::string& role, const hal::Pose2& robot, double pan, double tilt,
                                           std::vector<std::uint8_t>& rgb) const {
    auto it = devices_.find(role);
    const auto* camera = it == devices_.end() ? nullptr : dynamic_cast<const mocks::SimCamera*>(it->second.get());
    if (camera == nullptr) {
      throw RunError("the board has no simulated camera '" + role + "' (give --sim " + role +
                     " for a board whose camera is real)");
    }
    camera->render_clean(robot, pan, tilt, rgb);
    return {static_cast<std::uint32_t>(camera->renderer().width()), static_cast<std::uint32_t>(camera->renderer().height())};
  }

  std::optional<mocks::SimWorldState> world_state() const {
    if (!world_) return std::nullopt;
    return world_->current();
  }

  std::optional<localization::PoseEstimate> estimate() const {
    if (estimate_channel_ == nullptr || !estimate_channel_->peek().written()) return std::nullopt;
    return estimate_channel_->peek().value;
  }

  std::uint64_t ticks_for(double duration_s) const {
    return static_cast<std::uint64_t>(std::llround(duration_s * 1e6 / static_cast<double>(board_.base_period_us)));
  }

 private:
  void build_world() {
    if (!board_simulates_any(board_) || options_.replay != nullptr) return;  // a replay has no world
    world_ = std::make_unique<mocks::SimWorld>(world_config(board_, options_.seed, device_clock_->now()));
  }

  void build_devices() {
    BuildContext ctx{*device_clock_, world_.get(), &board_.field.model, &board_};
    if (!options_.record_file.empty()) recorder_ = open_recorder(board_, options_, !realtime_);
    for (const auto& [role, spec] : board_.devices) {
      if (options_.replay != nullptr) {
        devices_[role] = replay_device(*options_.replay, role, *device_clock_);
        continue;
      }
      const Registry& registry = board_.registry ? *board_.registry : Registry::builtin();
      const BackendSpec* backend = registry.backend(spec.kind, spec.backend);
      devices_[role] = backend->make(spec, ctx);
      if (recorder_) devices_[role] = record_device(*recorder_, spec, std::move(devices_[role]), *device_clock_);
    }
  }

  void start_devices() {
    for (auto& [role, device] : devices_) {
      auto configured = device->configure();
      if (!configured) throw RunError("configuring " + std::string(configured.error().message()));
      if (configured->outcome == hal::ConfigureReport::Outcome::adjusted) {
        adjustments_.push_back(role + ": " + configured->adjustments);
      }
      auto started = device->start();
      if (!started) throw RunError("starting " + std::string(started.error().message()));
    }
  }

  void stop_devices() {
    for (auto it = devices_.rbegin(); it != devices_.rend(); ++it) (void)it->second->stop();
  }

  executive::TaskConfig task_config(const TaskSpec& t) const {
    return {t.name,
            t.divisor,
            t.offset,
            std::chrono::microseconds(t.budget_us),
            t.overrun == "stop" ? executive::OverrunPolicy::stop : executive::OverrunPolicy::skip,
            t.thread == "own" ? executive::ThreadPlacement::own : executive::ThreadPlacement::tick,
            std::chrono::microseconds(t.inject_exec_us)};
  }

  void build_tasks() {
    auto& odom_pose = exec_->channel<PoseEstimate>("odometry_pose");
    auto& wheel_command = exec_->channel<hal::WheelSpeeds>("wheel_command");
    auto& estimate = exec_->channel<PoseEstimate>("pose_estimate");
    estimate_channel_ = &estimate;

    auto* drive = as<hal::WheelDrive>(devices_, "drive");
    const auto& geometry = board_.device("drive")->role_params;
    const auto& start = board_.world.numbers("start");
    PoseEstimate initial;
    initial.pose = {start[0], start[1], hal::wrap_angle(hal::deg_to_rad(start[2]))};
    const hal::WheelGeometry wheels = drive_geometry(geometry);
    odometry_ = std::make_unique<localization::WheelOdometry>(
        localization::WheelOdometryConfig{wheels, board_.localization.number("odometry_k")});
    odometry_->reset(initial);
    fused_ = board_.localization.string("method") != "odometry";  // fused or multi_hypothesis
    // Scored on the field's grid too, when it has one (the AVBSLS paper's measure).
    truth_.estimate = localization::ErrorStatistics(board_.field.model);
    truth_.odometry = localization::ErrorStatistics(board_.field.model);
    truth_.ballblaster = localization::ErrorStatistics(board_.field.model);
    if (fused_) {
      try {
        localizer_ = std::make_unique<localization::RobotLocalizer>(robot_localizer_config(board_, initial.pose),
                                                                    board_.field.model);
      } catch (const std::invalid_argument& e) {
        throw RunError(e.what());
      } catch (const BoardError& e) {
        throw RunError(e.what());
      }
      odometry_steps_ = localization::OdometrySteps(
          std::chrono::milliseconds(board_.localization.integer("step_ms")));
      odometry_steps_channel_ = &exec_->channel<localization::OdometrySteps>("odometry_steps");
      correction_channel_ = &exec_->channel<hal::Pose2>("odometry_correction");
      if (localizer_->ballblaster()) ballblaster_channel_ = &exec_->channel<PoseEstimate>("ballblaster_estimate");
      build_paper_methods();
    }
    odometry_channel_ = &odom_pose;

    // Made before the tasks, which are built in name order (the camera's before the head's).
    if (board_.task("head") != nullptr) head_history_channel_ = &exec_->channel<vision::HeadHistory>("head_history");
    if (board_.task("compass") != nullptr) compass_channel_ = &exec_->channel<hal::CompassSample>("compass_heading");
    if (board_.task("camera") != nullptr) percepts_channel_ = &exec_->channel<vision::Percepts>("percepts");
    if (board_.task("omni_camera") != nullptr) {
      omni_percepts_channel_ = &exec_->channel<vision::OmniPercepts>("omni_percepts");
    }
    if (board_.task("omni_candidates") != nullptr) {
      omni_candidates_channel_ = &exec_->channel<vision::OmniCandidatePercepts>("omni_candidates");
    }
    if (board_.task("front_camera") != nullptr) {
      front_codes_channel_ = &exec_->channel<vision::FrontCodePercepts>("front_codes");
    }
    wheel_command_channel_ = &wheel_command;
    if (board_.task("strategy") != nullptr) {
      head_request_channel_ = &exec_->channel<behaviour::HeadRequest>("head_request");
      stall_channel_ = &exec_->channel<behaviour::Stall>("stall");  // the fused filter reads it
    }
    for (const auto& spec : board_.tasks) {
      const auto cfg = task_config(spec);
      if (spec.name == "odometry") {
        const auto id = exec_->add_task(cfg, [this, drive](const TickContext&) {
          auto sample = drive->read_encoders();
          if (!sample) return;  // the drive's health has counted it; the pose keeps its last value
          odometry_->update(*sample);
          odom_writer_.write(odometry_->estimate(), sample->stamp);
          if (odometry_steps_channel_ && odometry_steps_.add(odometry_->last_increment(), odometry_->estimate().pose)) {
            steps_writer_.write(odometry_steps_, sample->stamp);
          }
        });
        odom_writer_ = exec_->writes(id, odom_pose);
        if (odometry_steps_channel_) steps_writer_ = exec_->writes(id, *odometry_steps_channel_);
      } else if (spec.name == "wheels") {
        exec_->add_task(cfg, [drive](const TickContext& ctx) {
          (void)drive->run_loops(ctx.release);  // a fault stops the wheels and shows in the drive's health
        });
      } else if (spec.name == "motion") {
        control::PathFollowerConfig pc;
        pc.route = options_.route ? *options_.route : board_.route;  // --path overrides the board's
        pc.lookahead_m = board_.motion.number("lookahead_m");
        pc.cruise_speed_m_s = board_.motion.number("cruise_speed_m_s");
        pc.wheels = wheels;
        follower_ = std::make_unique<control::PathFollower>(std::move(pc));
        truth_.truth_by_waypoint.resize(follower_->route().waypoints.size());
        truth_.estimate_by_waypoint.resize(follower_->route().waypoints.size());
        // It steers by the odometry's pose, fresh at its own rate; with the fused method,
        // corrected by the filter's latest estimate (the filter runs slower, and later).
        const auto id = exec_->add_task(cfg, [this, drive](const TickContext& ctx) {
          const auto& pose = motion_reader_.read();
          if (!pose.written()) return;
          hal::Pose2 at = pose.value.pose;
          if (correction_channel_) at = hal::compose(correction_reader_.read().value, at);
          const hal::WheelSpeeds speeds = follower_->update(at, ctx.release);
          (void)drive->set_wheel_speeds(speeds);  // a refusal shows in the drive's health
          command_writer_.write(speeds, pose.stamp);
          if (turn_to_landmarks_rad_ > 0.0) turn_to_landmark(at, ctx.release);
        });
        motion_reader_ = exec_->reads(id, odom_pose);
        turn_to_landmarks_rad_ = hal::deg_to_rad(board_.motion.number("turn_to_landmarks_deg"));
        if (turn_to_landmarks_rad_ > 0.0) {
          if (omni_candidates_channel_ == nullptr) {
            throw RunError(board_.file + ": [motion] turn_to_landmarks_deg needs an omni_candidates task to find the "
                           "landmarks it turns to");
          }
          motion_candidates_reader_ = exec_->reads(id, *omni_candidates_channel_);
        }
        if (correction_channel_) correction_reader_ = exec_->reads(id, *correction_channel_);
        command_writer_ = exec_->writes(id, wheel_command);
      } else if (spec.name == "localization") {
        if (fused_) {
          add_fused_localization_task(cfg, estimate);
        } else {
          // Method "odometry": the estimate is dead reckoning alone.
          const auto id = exec_->add_task(cfg, [this](const TickContext&) {
            const auto& odom = localization_reader_.read();
            if (odom.written()) estimate_writer_.write(odom.value, odom.stamp);
          });
          localization_reader_ = exec_->reads(id, odom_pose);
          estimate_writer_ = exec_->writes(id, estimate);
        }
      } else if (spec.name == "compass") {
        auto& heading = *compass_channel_;
        auto* compass = as<hal::Compass>(devices_, "compass");
        const auto id = exec_->add_task(cfg, [this, compass](const TickContext&) {
          auto sample = compass->read();
          if (sample) compass_writer_.write(*sample, sample->stamp);
        });
        compass_writer_ = exec_->writes(id, heading);
      } else if (spec.name == "sensors") {
        add_sensors_task(cfg);
      } else if (spec.name == "head") {
        add_head_task(cfg);
      } else if (spec.name == "camera") {
        add_camera_task(cfg);
      } else if (spec.name == "omni_camera") {
        add_omni_camera_task(cfg);
      } else if (spec.name == "omni_candidates") {
        add_omni_candidates_task(cfg);
      } else if (spec.name == "front_camera") {
        add_front_camera_task(cfg);
      } else if (spec.name == "strategy") {
        add_strategy_task(cfg, wheels);
      }
    }
    for (auto& run : paper_methods_) run->by_waypoint.resize(truth_.truth_by_waypoint.size());
    // Every estimate scored against the truth, the acted-on one first, under the names the
    // summary's methods give them; the track keeps the same ones.
    compared_.push_back(
        {board_.localization.string("method"), estimate_channel_, &truth_.estimate, &truth_.estimate_at_stops});
    if (fused_) compared_.push_back({"odometry", odometry_channel_, &truth_.odometry, &truth_.odometry_at_stops});
    if (ballblaster_channel_) {
      compared_.push_back({"ballblaster", ballblaster_channel_, &truth_.ballblaster, &truth_.ballblaster_at_stops});
    }
    if (options_.keep_track) {
      std::vector<std::string> names;
      for (const auto& c : compared_) names.push_back(c.name);
      track_ = std::make_unique<TrackRecorder>(names, world_ != nullptr, options_.track_interval_s,
                                               board_.base_period_us, options_.duration_s);
      track_estimates_.resize(compared_.size());
    }
    if (!realtime_) {
      for (const auto& [role, device] : devices_) health_watch_.push_back({&role, device.get(), device->health().state});
      // The localization filter's health too, from its start (a kidnapping shows there).
      if (localizer_) health_watch_.push_back({&kLocalizationRole, nullptr, hal::HealthState::ok});
      health_log_.reserve(kHealthEventRoom);
    }
    exec_->set_after_tick([this](const TickContext& ctx) { monitor(ctx); });
    exec_->set_safe_stop([this] { safe_stop(); });
    exec_->set_stop_request(options_.stop_request);
    // The tick thread must not block on stderr: overruns go into a fixed ring, printed
    // between chunks of ticks by drain_overrun_log().
    exec_->set_overrun_log([this](const std::string& task, std::uint64_t tick, std::uint64_t count) {
      if (overrun_log_count_ == overrun_log_.size()) {
        ++overrun_log_lost_;
        return;
      }
      overrun_log_[overrun_log_count_++] = {task.c_str(), tick, count};
    });
  }

  // [localization] compare's paper methods (not "ballblaster": the localizer runs that one),
  // each with its fix channel and its score.
  void build_paper_methods() {
    const auto& fuse = board_.localization.strings("fuse");
    for (const auto& name : board_.localization.strings("compare")) {
      if (name == "ballblaster") continue;
      auto run = std::make_unique<PaperMethodRun>();
      run->name = name;
      try {
        run->method = make_paper_method(board_, name);
      } catch (const BoardError& e) {
        throw RunError(e.what());
      }
      run->fuse = std::find(fuse.begin(), fuse.end(), name) != fuse.end();
      run->channel = &exec_->channel<localization::PoseFix>(name + "_fix");
      if (name == "ersow") run->static_area = ersow_static_area(board_);
      run->stats = localization::ErrorStatistics(board_.field.model);
      paper_methods_.push_back(std::move(run));
    }
  }

  // Each paper method's attempt on this cycle's inputs, published; a fix the board fuses
  // goes into the filter.
  void run_paper_methods(const TickContext& ctx, const localization::OdometrySteps& steps,
                         const executive::Sample<vision::Percepts>* percepts,
                         const executive::Sample<hal::CompassSample>* compass,
                         const executive::Sample<vision::OmniPercepts>* omni,
                         const executive::Sample<vision::FrontCodePercepts>* codes) {
    localization::MethodInputs in;
    in.now = ctx.release;
    in.odometry = &steps;
    in.estimate_stamp = localizer_->stamp();
    if (percepts && percepts->written() && percepts->version != method_percepts_version_) {
      method_percepts_version_ = percepts->version;
      in.percepts = &percepts->value;
    }
    if (omni && omni->written() && omni->version != method_omni_version_) {
      method_omni_version_ = omni->version;
      in.omni = &omni->value;
    }
    if (codes && codes->written() && codes->version != method_codes_version_) {
      method_codes_version_ = codes->version;
      in.codes = &codes->value;
    }
    if (compass && compass->written()) in.compass = &compass->value;
    const PoseEstimate before = localizer_->estimate();
    in.estimate = &before;
    for (auto& run : paper_methods_) {
      const localization::PoseFix fix = run->method->locate(in);
      if (fix.status == localization::FixStatus::no_measurement) continue;
      ++run->attempts;
      run->writer.write(fix, fix.stamp);
      if (run->fuse && fix.valid()) run->method->fuse(*localizer_, fix);
    }
  }

  // Method "fused": the odometry's new steps first (the filter's time moves to the
  // newest), then the compass and the newest percepts, each at its capture time; then the
  // paper methods on the same inputs.
  void add_fused_localization_task(const executive::TaskConfig& cfg, executive::Channel<PoseEstimate>& estimate) {
    const bool compass = board_.task("compass") != nullptr && board_.localization.boolean("compass");
    const bool camera = board_.task("camera") != nullptr;
    const bool use_candidates = board_.localization.boolean("candidates");
    if (use_candidates && omni_candidates_channel_ == nullptr) {
      throw RunError(board_.file + ": [localization] candidates = true needs an omni_candidates task");
    }
    const auto id = exec_->add_task(cfg, [this, compass, camera, use_candidates](const TickContext& ctx) {
      const auto& steps = steps_reader_.read();
      if (!steps.written()) return;
      localizer_->add_odometry(steps.value);
      if (stall_channel_) {
        const auto& stall = localization_stall_reader_.read();
        if (stall.written() && stall.value.number != stalls_discounted_) {
          stalls_discounted_ = stall.value.number;
          (void)localizer_->discount_travel(stall.value.from, stall.value.to);
        }
      }
      const executive::Sample<hal::CompassSample>* heading = nullptr;
      const executive::Sample<vision::Percepts>* percepts = nullptr;
      if (compass) {
        heading = &compass_reader_.read();
        if (heading->written()) localizer_->add_compass(heading->value);
      }
      if (camera) {
        percepts = &percepts_reader_.read();
        if (percepts->written()) localizer_->add_percepts(percepts->value);
      }
      const executive::Sample<vision::OmniPercepts>* omni = omni_percepts_channel_ ? &omni_percepts_reader_.read() : nullptr;
      if (use_candidates) {
        const auto& c = localization_candidates_reader_.read();
        if (c.written()) localizer_->add_candidates(c.value);
      }
      const executive::Sample<vision::FrontCodePercepts>* codes =
          front_codes_channel_ ? &front_codes_reader_.read() : nullptr;
      if (!paper_methods_.empty()) run_paper_methods(ctx, steps.value, percepts, heading, omni, codes);
      estimate_writer_.write(localizer_->estimate(), localizer_->stamp());
      correction_writer_.write(localizer_->correction(), localizer_->stamp());
      if (const auto* b = localizer_->ballblaster()) ballblaster_writer_.write(b->estimate(), localizer_->stamp());
    });
    correction_writer_ = exec_->writes(id, *correction_channel_);
    if (ballblaster_channel_) ballblaster_writer_ = exec_->writes(id, *ballblaster_channel_);
    steps_reader_ = exec_->reads(id, *odometry_steps_channel_);
    if (compass) compass_reader_ = exec_->reads(id, *compass_channel_);
    if (camera) percepts_reader_ = exec_->reads(id, *percepts_channel_);
    estimate_writer_ = exec_->writes(id, estimate);
    for (auto& run : paper_methods_) run->writer = exec_->writes(id, *run->channel);
    if (omni_percepts_channel_) omni_percepts_reader_ = exec_->reads(id, *omni_percepts_channel_);
    if (front_codes_channel_) front_codes_reader_ = exec_->reads(id, *front_codes_channel_);
    if (use_candidates) localization_candidates_reader_ = exec_->reads(id, *omni_candidates_channel_);
    if (stall_channel_) localization_stall_reader_ = exec_->reads(id, *stall_channel_);
  }

  // An overrun with policy `stop`, or a stop request: wheels to zero, the head holds where it is.
  void safe_stop() {
    if (auto* drive = as<hal::WheelDrive>(devices_, "drive")) {
      (void)drive->set_wheel_speeds({});
      // Software speed loops (pid) are run by the wheels task, which runs no more: a zero
      // target alone would leave the motors at their last duty. Stopping sets it to zero.
      if (drive->runs_loops()) (void)drive->stop();
    }
    if (auto* head = as<hal::PanTiltHead>(devices_, "pan_tilt")) {
      if (auto s = head->read_state(kHeadReadTimeout)) {
        (void)head->command({s->pan_rad, s->tilt_rad, 0.0});
      }
    }
  }

  void add_sensors_task(const executive::TaskConfig& cfg) {
    auto* balls = as<hal::DigitalInputs>(devices_, "ball_sensors");
    auto* sonar = as<hal::RangeSensor>(devices_, "sonar");
    auto* roller = as<hal::DigitalOutput>(devices_, "roller");
    if (balls) {
      // Each channel's meaning (the role's `meanings`): ball held comes from the ball_held
      // channels only; a reverse_collision or lift_off channel publishes its own channel.
      const auto meanings = ball_sensor_meanings(*board_.device("ball_sensors"));
      for (std::size_t ch = 0; ch < meanings.size() && ch < balls->channel_count(); ++ch) {
        if (meanings[ch] == "reverse_collision") {
          reverse_collision_lines_.push_back(ch);
        } else if (meanings[ch] == "lift_off") {
          lift_off_lines_.push_back(ch);
        } else {
          ball_held_lines_.push_back(ch);
        }
      }
      ball_channel_ = &exec_->channel<hal::DigitalSample>("ball_held");
      if (!reverse_collision_lines_.empty()) {
        reverse_collision_channel_ = &exec_->channel<hal::DigitalSample>("reverse_collision");
      }
      if (!lift_off_lines_.empty()) lift_off_channel_ = &exec_->channel<hal::DigitalSample>("lift_off");
    }
    auto* range_channel = sonar ? &exec_->channel<hal::RangeSample>("sonar_range") : nullptr;
    range_channel_ = range_channel;
    const auto id = exec_->add_task(cfg, [this, balls, sonar, roller](const TickContext& ctx) {
      if (balls) {
        std::array<hal::DigitalEdge, 16> edges{};
        (void)balls->read_edges(edges);  // drains the queue; the level below is what counts
        // Active when any of its channels is (the Ball Blaster's two detectors across the
        // roller: "ball held" when either sees the ball).
        const auto any_active = [&](const std::vector<std::size_t>& lines) {
          hal::DigitalSample out{false, ctx.release};
          for (const std::size_t ch : lines) {
            auto s = balls->read(ch);
            if (s && s->active) out = *s;
          }
          return out;
        };
        const hal::DigitalSample held = any_active(ball_held_lines_);
        ball_writer_.write(held, held.stamp);
        if (roller) (void)roller->write(held.active);
        if (reverse_collision_channel_) {
          const auto s = any_active(reverse_collision_lines_);
          reverse_collision_writer_.write(s, s.stamp);
        }
        if (lift_off_channel_) {
          const auto s = any_active(lift_off_lines_);
          lift_off_writer_.write(s, s.stamp);
        }
      }
      if (sonar) {
        auto r = sonar->read();
        if (r) range_writer_.write(*r, r->stamp);
      }
    });
    if (balls) ball_writer_ = exec_->writes(id, *ball_channel_);
    if (reverse_collision_channel_) reverse_collision_writer_ = exec_->writes(id, *reverse_collision_channel_);
    if (lift_off_channel_) lift_off_writer_ = exec_->writes(id, *lift_off_channel_);
    if (sonar) range_writer_ = exec_->writes(id, *range_channel);
  }

  void add_camera_task(const executive::TaskConfig& cfg) {
    auto* camera = as<hal::Camera>(devices_, "head_camera");
    try {
      pipeline_ = std::make_unique<vision::FramePipeline>(vision_table(board_), vision_pipeline_config(board_, "head_camera"));
    } catch (const BoardError& e) {
      throw RunError(e.what());
    }
    auto& percepts = *percepts_channel_;
    const bool on_head = pipeline_->config().on_head && head_history_channel_ != nullptr;
    const auto id = exec_->add_task(cfg, [this, camera, on_head](const TickContext&) {
      auto frame = camera->acquire(std::chrono::milliseconds(5));
      if (!frame) return;  // no new frame yet, or a fault: the camera's health has it
      // Bearings with the head's angles when the frame was exposed: the head task's
      // history, which is empty until the head has been read (those frames are counted,
      // not guessed at).
      pipeline_->process(*frame, on_head ? &head_history_reader_.read().value : nullptr, percepts_);
      camera->release(*frame);
      percept_writer_.write(percepts_, percepts_.capture_time);
    });
    percept_writer_ = exec_->writes(id, percepts);
    if (on_head) head_history_reader_ = exec_->reads(id, *head_history_channel_);
  }

  // The omni camera's L corners (the ERSOW paper's landmarks, vision/omni_l_corners.hpp),
  // each frame's on the omni_percepts channel at its capture time.
  void add_omni_camera_task(const executive::TaskConfig& cfg) {
    auto* camera = as<hal::Camera>(devices_, "omni_camera");
    try {
      omni_model_ = omni_camera_model(board_);
      omni_stage_ = std::make_unique<vision::OmniLCornerStage>(omni_model_->intrinsics, omni_model_->viewpoint_height_m,
                                                               vision_table(board_),
                                                               vision::colour_class_named("white").value());
    } catch (const BoardError& e) {
      throw RunError(e.what());
    }
    const auto id = exec_->add_task(cfg, [this, camera](const TickContext&) {
      auto frame = camera->acquire(std::chrono::milliseconds(5));
      if (!frame) return;  // no new frame yet, or a fault: the camera's health has it
      omni_stage_->process(*frame, omni_percepts_);
      camera->release(*frame);
      omni_writer_.write(omni_percepts_, omni_percepts_.capture_time);
    });
    omni_writer_ = exec_->writes(id, *omni_percepts_channel_);
  }

  // The SanBot paper's landmark candidates (vision/omni_candidates.hpp), each frame's on the
  // omni_candidates channel at its capture time.
  void add_omni_candidates_task(const executive::TaskConfig& cfg) {
    if (board_.task("omni_camera") != nullptr) {
      throw RunError(board_.file + ": the omni_camera and omni_candidates tasks would share the omni camera's frames: "
                     "give the board one of them");
    }
    auto* camera = as<hal::Camera>(devices_, "omni_camera");
    try {
      candidate_finder_ = std::make_unique<vision::OmniCandidateFinder>(omni_camera_model(board_).intrinsics,
                                                                        vision::OmniCandidateConfig{});
    } catch (const BoardError& e) {
      throw RunError(e.what());
    } catch (const std::invalid_argument& e) {
      throw RunError(board_.file + ": [devices.omni_camera]: " + e.what());
    }
    const auto id = exec_->add_task(cfg, [this, camera](const TickContext&) {
      auto frame = camera->acquire(std::chrono::milliseconds(5));
      if (!frame) return;  // no new frame yet, or a fault: the camera's health has it
      const auto unreadable = candidate_finder_->unreadable_frames();
      omni_candidates_.capture_time = frame->capture_time;
      omni_candidates_.count = candidate_finder_->find(*frame, omni_candidates_.candidates);
      omni_candidates_.processed = candidate_finder_->unreadable_frames() == unreadable;
      camera->release(*frame);
      omni_candidates_writer_.write(omni_candidates_, omni_candidates_.capture_time);
    });
    omni_candidates_writer_ = exec_->writes(id, *omni_candidates_channel_);
  }

  // The SanBot paper's front camera (sec. 4.4): images are taken only when the omni camera
  // has a candidate within front_read_within_deg of the heading, and, here, only while the
  // robot stands still (the route's stops, where the paper measures; a 1280 x 1024 frame
  // taken while driving is smeared). The codes are read in the column of the candidate
  // nearest the heading.
  void add_front_camera_task(const executive::TaskConfig& cfg) {
    if (omni_candidates_channel_ == nullptr) {
      throw RunError(board_.file + ": the front_camera task reads where the omni camera finds candidates: it needs an "
                     "omni_candidates task");
    }
    auto* camera = as<hal::Camera>(devices_, "front_camera");
    try {
      front_lens_ = vision_camera(board_, "front_camera");
    } catch (const BoardError& e) {
      throw RunError(e.what());
    }
    vision::PayloadLimits limits;  // a code's pose on the field, its size the default's
    limits.half_length_m = board_.field.model.length_m / 2;
    limits.half_width_m = board_.field.model.width_m / 2;
    qr_reader_ = std::make_unique<vision::QrLandmarkReader>(limits);
    const double within = hal::deg_to_rad(board_.vision.number("front_read_within_deg"));
    const double column = hal::deg_to_rad(board_.vision.number("front_read_column_deg"));
    const auto id = exec_->add_task(cfg, [this, camera, within, column](const TickContext& ctx) {
      const auto& candidates = front_candidates_reader_.read();
      const auto& command = front_command_reader_.read();
      if (!candidates.written() || !command.written()) return;
      for (const double w : command.value.rad_s) {
        if (w != 0.0) {  // moving
          front_still_since_.reset();
          return;
        }
      }
      if (!front_still_since_) front_still_since_ = command.stamp;
      // A candidate seen since the robot came to rest (the motors' lag after the zero
      // command, kStillAfter), in the window straight ahead.
      if (candidates.value.capture_time < *front_still_since_ + kStillAfter ||
          ctx.release - candidates.value.capture_time > std::chrono::milliseconds(500)) {
        return;
      }
      const vision::OmniCandidate* guide = vision::nearest_candidate(candidates.value);
      if (guide == nullptr || std::abs(guide->bearing_rad) > within) return;
      auto frame = camera->acquire(std::chrono::milliseconds(5));
      if (!frame) return;  // no new frame yet, or a fault: the camera's health has it
      front_codes_.capture_time = frame->capture_time;
      front_codes_.guide_bearing_rad = guide->bearing_rad;
      const auto region = vision::region_for_bearing(front_lens_, guide->bearing_rad, column);
      front_codes_.count = region ? qr_reader_->read(*frame, front_codes_.codes, region) : 0;
      camera->release(*frame);
      front_codes_writer_.write(front_codes_, front_codes_.capture_time);
    });
    front_candidates_reader_ = exec_->reads(id, *omni_candidates_channel_);
    front_command_reader_ = exec_->reads(id, *wheel_command_channel_);
    front_codes_writer_ = exec_->writes(id, *front_codes_channel_);
  }

  // The SanBot rule (sec. 4.4) at a stop: once the robot holds still, if no omni candidate
  // is within turn_to_landmarks_deg of the heading, it turns to face the nearest one (a few
  // times a stop at most, should candidates keep moving).
  void turn_to_landmark(const hal::Pose2& at, hal::Timestamp now) {
    if (follower_->stops_made() != turn_stop_) {
      turn_stop_ = follower_->stops_made();
      turns_this_stop_ = 0;
    }
    if (follower_->phase() != control::FollowerPhase::holding) {
      not_holding_since_ = now;
      return;
    }
    const auto& c = motion_candidates_reader_.read();
    if (!c.written() || c.value.capture_time <= not_holding_since_ || turns_this_stop_ >= kMaxTurnsPerStop) return;
    // A candidate already within the window is read where it is: no turn.
    const vision::OmniCandidate* nearest = vision::nearest_candidate(c.value);
    if (nearest == nullptr || std::abs(nearest->bearing_rad) <= turn_to_landmarks_rad_) return;
    if (follower_->turn_at_stop(at.theta_rad + nearest->bearing_rad)) {
      ++turns_this_stop_;
      ++landmark_turns_;
      not_holding_since_ = now;
    }
  }

  // Each new omni frame's corners against the world at its capture time: the field's L
  // corners inside the floor view's reach (and 20 cells, the detector's border, from its
  // edge), whether a reported corner is within 10 cm of each, and how far off.
  void score_omni_percepts() {
    if (omni_percepts_channel_ == nullptr) return;
    const auto& p = omni_percepts_channel_->peek();
    if (p.version == omni_truth_.last_version) return;
    omni_truth_.last_version = p.version;
    ++omni_truth_.frames;
    if (!p.value.processed) return;
    ++omni_truth_.processed;
    omni_truth_.corners += p.value.corner_count;
    const hal::Pose2 truth = world_->state_at(p.value.capture_time).pose;
    const auto& view = omni_stage_->floor_view();
    const double c = std::cos(truth.theta_rad), s = std::sin(truth.theta_rad);
    const double border = vision::LCornerConfig{}.border_px;
    for (const auto& corner : board_.field.model.corners) {
      if (corner.kind != "L") continue;
      const double dx = corner.position[0] - truth.x_m, dy = corner.position[1] - truth.y_m;
      const double ahead = c * dx + s * dy, left = -s * dx + c * dy;
      const auto cell = view.grid_position(ahead, left);
      if (!cell || (*cell)[0] < border || (*cell)[1] < border || (*cell)[0] > view.cells() - 1 - border ||
          (*cell)[1] > view.cells() - 1 - border) {
        continue;
      }
      const auto pixel = view.image_pixel(ahead, left);
      if (!pixel) continue;
      ++omni_truth_.in_view;
      double best = 0.1;
      const vision::OmniCorner* found = nullptr;
      for (std::size_t i = 0; i < p.value.corner_count; ++i) {
        const auto& o = p.value.corners[i];
        const double d = std::hypot(o.floor_m[0] - ahead, o.floor_m[1] - left);
        if (d < best) {
          best = d;
          found = &o;
        }
      }
      if (found == nullptr) continue;
      ++omni_truth_.found;
      omni_truth_.floor_sq_sum += best * best;
      omni_truth_.pixel_sq_sum +=
          0.5 * (std::pow(found->pixel[0] - (*pixel)[0], 2) + std::pow(found->pixel[1] - (*pixel)[1], 2));
    }
  }

  void summarize_omni_vision(OmniVisionReport& r) const {
    r.enabled = true;
    r.frames = omni_stage_->frames();
    r.processed = omni_stage_->frames() - omni_stage_->unreadable_frames();
    r.corners = omni_truth_.corners;
    r.scored = world_ != nullptr;
    r.field_corners_in_view = omni_truth_.in_view;
    r.field_corners_found = omni_truth_.found;
    if (omni_truth_.found > 0) {
      const auto n = static_cast<double>(omni_truth_.found);
      r.corner_pixel_rmse_px = std::sqrt(omni_truth_.pixel_sq_sum / n);
      r.corner_floor_rmse_m = std::sqrt(omni_truth_.floor_sq_sum / n);
    }
  }

  void add_head_task(const executive::TaskConfig& cfg) {
    auto* head = as<hal::PanTiltHead>(devices_, "pan_tilt");
    auto& state = exec_->channel<hal::PanTiltState>("head_state");
    const auto limits = head->limits();
    // Sweep between 80% of the pan limits, level, the way a robot looks for landmarks.
    const std::array<double, 2> targets = {0.8 * limits.pan_min_rad, 0.8 * limits.pan_max_rad};
    const double level = std::clamp(0.0, limits.tilt_min_rad, limits.tilt_max_rad);
    // [head] mode = "landmark_search" (without a strategy, which points the head itself).
    if (head_request_channel_ == nullptr && board_.head.string("mode") == "landmark_search" && percepts_channel_) {
      behaviour::LandmarkSearchConfig c;
      c.pan_min_rad = 0.9 * limits.pan_min_rad;
      c.pan_max_rad = 0.9 * limits.pan_max_rad;
      c.tilt_rad = std::clamp(hal::deg_to_rad(board_.head.number("tilt_deg")), limits.tilt_min_rad, limits.tilt_max_rad);
      c.step_rad = hal::deg_to_rad(board_.head.number("step_deg"));
      c.hold_s = board_.head.number("hold_s");
      landmark_search_ = std::make_unique<behaviour::LandmarkSearch>(c);
    }
    // [head] mode = "beacons" (SAURO, sec. 4: the path's positions are known beforehand, so
    // the head turns toward the landmarks while the robot moves): the pan that points at the
    // middle of the field's beacons from the pose the robot acts on.
    const auto& beacons = board_.field.model.beacons;
    const bool at_beacons = head_request_channel_ == nullptr && board_.head.string("mode") == "beacons" && !beacons.empty();
    std::array<double, 2> beacon_centre{};
    for (const auto& b : beacons) {
      beacon_centre[0] += b.position[0] / static_cast<double>(beacons.size());
      beacon_centre[1] += b.position[1] / static_cast<double>(beacons.size());
    }
    const double beacon_tilt = std::clamp(hal::deg_to_rad(board_.head.number("tilt_deg")), limits.tilt_min_rad, limits.tilt_max_rad);
    const auto id = exec_->add_task(cfg, [this, head, targets, level, at_beacons, beacon_centre, beacon_tilt,
                                          limits](const TickContext& ctx) {
      auto s = head->read_state(kHeadReadTimeout);
      if (!s) return;
      head_writer_.write(*s, s->stamp);
      head_history_.record(*s);
      head_history_writer_.write(head_history_, s->stamp);
      if (at_beacons) {
        const auto& pose = head_pose_reader_.read();
        if (!pose.written()) return;
        hal::Pose2 at = pose.value.pose;
        if (correction_channel_) at = hal::compose(head_correction_reader_.read().value, at);
        const double pan = std::clamp(
            hal::wrap_angle(std::atan2(beacon_centre[1] - at.y_m, beacon_centre[0] - at.x_m) - at.theta_rad),
            limits.pan_min_rad, limits.pan_max_rad);
        // A new goal only when it moved by more than a servo's step: still at a stop.
        if (!head_looking_ || std::abs(pan - head_goal_[0]) > 0.01) {
          head_goal_ = {pan, beacon_tilt};
          head_looking_ = true;
          (void)head->command({pan, beacon_tilt, 0.0});
        }
        return;
      }
      if (head_request_channel_ != nullptr || landmark_search_) {
        const auto& request = landmark_search_ ? landmark_request(ctx, *s) : head_request_reader_.read();
        if (request.written() && request.value.mode == behaviour::HeadRequest::Mode::look) {
          // A new goal only when it moved: a servo commanded to where it goes keeps going.
          const auto& r = request.value;
          if (!head_looking_ || std::abs(r.pan_rad - head_goal_[0]) > 0.005 || std::abs(r.tilt_rad - head_goal_[1]) > 0.005) {
            head_goal_ = {r.pan_rad, r.tilt_rad};
            head_looking_ = true;
            (void)head->command({r.pan_rad, r.tilt_rad, 0.0});
          }
          return;
        }
        head_looking_ = false;
      }
      if (!s->moving) {
        sweep_index_ = 1 - sweep_index_;
        (void)head->command({targets[sweep_index_], level, 0.0});
      }
    });
    head_writer_ = exec_->writes(id, state);
    head_history_writer_ = exec_->writes(id, *head_history_channel_);
    head_state_channel_ = &state;
    if (head_request_channel_ != nullptr) head_request_reader_ = exec_->reads(id, *head_request_channel_);
    if (landmark_search_) head_percepts_reader_ = exec_->reads(id, *percepts_channel_);
    if (at_beacons) {
      head_pose_reader_ = exec_->reads(id, *odometry_channel_);
      if (correction_channel_) head_correction_reader_ = exec_->reads(id, *correction_channel_);
    }
  }

  // The landmark search's look for this cycle, from the newest frame's poles and beacons.
  const executive::Sample<behaviour::HeadRequest>& landmark_request(const TickContext& ctx, const hal::PanTiltState& s) {
    const auto& p = head_percepts_reader_.read();
    behaviour::LandmarkView view;
    if (p.written()) {
      view.frame = p.value.sequence;
      view.capture_time = p.value.capture_time;
      for (std::size_t i = 0; i < p.value.pole_count && view.count < view.kMax; ++i, ++view.count) {
        view.bearing_rad[view.count] = p.value.poles[i].bearing_rad;
        view.complete[view.count] = p.value.poles[i].observation.complete;
      }
      for (std::size_t i = 0; i < p.value.beacon_count && view.count < view.kMax; ++i, ++view.count) {
        view.bearing_rad[view.count] = p.value.beacons[i].bearing_rad;
        view.complete[view.count] = true;  // a spot is whole or not there
      }
    }
    landmark_look_.value = landmark_search_->step(ctx.release, s.pan_rad, s.moving, view);
    landmark_look_.version = 1;
    return landmark_look_;
  }

  // The strategy: what the robot perceives and the pose it acts on (the odometry's,
  // corrected by the fused estimate as the motion task's is) in; a body twist and a
  // head request out.
  void add_strategy_task(const executive::TaskConfig& cfg, const hal::WheelGeometry& wheels) {
    auto* drive = as<hal::WheelDrive>(devices_, "drive");
    strategy_ = std::make_unique<behaviour::BallBlasterStrategy>(ball_blaster_config(board_));
    strategy_kinematics_ = std::make_unique<hal::WheelKinematics>(hal::WheelKinematics::checked(wheels, "strategy"));
    const auto id = exec_->add_task(cfg, [this, drive](const TickContext& ctx) {
      const auto& pose = strategy_pose_reader_.read();
      if (!pose.written()) return;
      behaviour::StrategyInput in;
      in.now = ctx.release;
      in.pose = pose.value.pose;
      in.wheel_pose = pose.value.pose;
      if (correction_channel_) in.pose = hal::compose(strategy_correction_reader_.read().value, in.pose);
      if (percepts_channel_) {
        const auto& p = strategy_percepts_reader_.read();
        if (p.written()) {
          const auto& ball = p.value.ball;
          in.ball = {p.value.sequence, ball.seen && ball.on_floor, p.value.capture_time, ball.bearing_rad,
                     ball.distance_m};
        }
      }
      if (ball_channel_) in.ball_held = strategy_ball_reader_.read().value.active;
      if (range_channel_) {
        const auto& r = strategy_range_reader_.read();
        if (r.written() && r.value.valid) in.sonar_m = r.value.distance_m;
        // An echo inside the minimum range is something against the front, not a free way.
        if (r.written() && !r.value.valid && r.value.distance_m <= sonar_min_m_) {
          in.sonar_m = behaviour::StallDetector::kTooNear;
        }
      }
      if (head_state_channel_) {
        const auto& h = strategy_head_reader_.read().value;
        in.head_pan_rad = h.pan_rad;
        in.head_moving = h.moving;
      }
      const behaviour::StrategyOutput out = strategy_->step(in);
      const hal::WheelSpeeds speeds = strategy_kinematics_->limited_wheel_speeds(out.twist);
      (void)drive->set_wheel_speeds(speeds);  // a refusal shows in the drive's health
      command_writer_.write(speeds, ctx.release);
      head_request_writer_.write(out.head, ctx.release);
      // The wheels turned in vain: the filter takes that travel back.
      if (stall_channel_ && strategy_->stall_detector().stalls() != stalls_published_) {
        stalls_published_ = strategy_->stall_detector().stalls();
        stall_writer_.write(strategy_->stall_detector().last(), ctx.release);
      }
    });
    strategy_pose_reader_ = exec_->reads(id, *odometry_channel_);
    if (correction_channel_) strategy_correction_reader_ = exec_->reads(id, *correction_channel_);
    if (percepts_channel_) strategy_percepts_reader_ = exec_->reads(id, *percepts_channel_);
    if (ball_channel_) strategy_ball_reader_ = exec_->reads(id, *ball_channel_);
    if (range_channel_) strategy_range_reader_ = exec_->reads(id, *range_channel_);
    if (head_state_channel_) strategy_head_reader_ = exec_->reads(id, *head_state_channel_);
    command_writer_ = exec_->writes(id, exec_->channel<hal::WheelSpeeds>("wheel_command"));
    head_request_writer_ = exec_->writes(id, *head_request_channel_);
    if (stall_channel_) stall_writer_ = exec_->writes(id, *stall_channel_);
    if (auto* sonar = as<hal::RangeSensor>(devices_, "sonar")) sonar_min_m_ = sonar->limits().min_m;
  }

  // Outside the schedule and the trace, on the tick thread: compares each newly published
  // estimate with the truth at the time of the data it came from.
  void monitor(const TickContext& ctx) {
    watch_health(ctx);
    if (ball_channel_ && ball_channel_->peek().value.active) ++truth_.ball_held_ticks;
    if (stall_channel_ && world_) {
      const auto& stall = stall_channel_->peek();
      if (stall.written() && stall.value.number != truth_.stalls_seen) {
        truth_.stalls_seen = stall.value.number;
        // Truly held: held still when the detector spoke (a graze earlier in the window
        // is not a hold).
        if (world_->last_held_at() + kHeldSlack >= stall.value.to) ++truth_.stalls_held;
      }
    }
    if (reverse_collision_channel_ && reverse_collision_channel_->peek().value.active) ++truth_.reverse_collision_ticks;
    if (lift_off_channel_ && lift_off_channel_->peek().value.active) ++truth_.lift_off_ticks;
    if (track_) record_track(ctx);
    if (!world_) return;
    score_percepts();
    score_omni_percepts();
    const hal::Pose2 truth_now = world_->state_at(ctx.release).pose;
    if (truth_.have_last) {
      truth_.distance += std::hypot(truth_now.x_m - truth_.last.x_m, truth_now.y_m - truth_.last.y_m);
    }
    truth_.last = truth_now;
    truth_.have_last = true;
    // Settled at a stop of the route: where the robot truly stands, against the waypoint.
    const bool at_stop = follower_ && follower_->settled();
    const std::uint64_t visit = at_stop ? follower_->stops_made() : 0;
    if (at_stop && visit != settled_visit_) {
      settled_visit_ = visit;
      settled_since_ = ctx.release;
    }
    if (at_stop) {
      const auto& w = follower_->route().waypoints[follower_->stop_waypoint()];
      const hal::Pose2 waypoint{w.x_m, w.y_m, w.heading_rad.value_or(truth_now.theta_rad)};
      truth_.truth_at_stops.add(visit, waypoint, truth_now);
      truth_.truth_by_waypoint[follower_->stop_waypoint()].add(visit, waypoint, truth_now);
    }
    const auto& est = estimate_channel_->peek();
    if (est.version == last_estimate_version_) return;
    last_estimate_version_ = est.version;
    // Every compared estimate (the acted-on one first, then dead reckoning and a compared
    // method) at the same instants; settled at a stop, against the truth there too.
    for (std::size_t i = 0; i < compared_.size(); ++i) {
      const auto& c = compared_[i];
      const auto& e = c.channel->peek();
      if (!e.written()) continue;
      const hal::Pose2 truth = world_->state_at(e.stamp).pose;
      c.stats->add(e.value, truth);
      if (!at_stop) continue;
      c.at_stops->add(visit, e.value.pose, truth);
      if (i == 0) truth_.estimate_by_waypoint[follower_->stop_waypoint()].add(visit, e.value.pose, truth);
    }
    score_paper_methods(at_stop, visit);
  }

  // Each device's health against the last tick's, and the localization filter's; a change
  // is kept with its error (an hal::Error is a fixed buffer, the filter's message static
  // text: nothing is allocated on the tick thread).
  void watch_health(const TickContext& ctx) {
    for (std::size_t i = 0; i < health_watch_.size(); ++i) {
      auto& w = health_watch_[i];
      HealthChange change{ctx.release - start_time_, i, w.last, w.last, std::nullopt, {}};
      if (w.device != nullptr) {
        const auto& h = w.device->health();
        change.to = h.state;
        change.error = h.last_error;
      } else {
        if (!localizer_->started()) continue;
        const auto h = localizer_->health();
        change.to = h.state;
        change.note = h.message;
      }
      if (change.to == w.last) continue;
      if (health_log_.size() < kHealthEventRoom) {
        health_log_.push_back(change);
      } else {
        ++health_events_dropped_;
      }
      w.last = change.to;
    }
  }

  static bool in_area(const std::optional<std::array<double, 4>>& area, const hal::Pose2& p) {
    return !area || (p.x_m >= (*area)[0] && p.x_m <= (*area)[1] && p.y_m >= (*area)[2] && p.y_m <= (*area)[3]);
  }

  // Each paper method's new fix against the truth at its capture time; at a stop, a fix
  // of a frame exposed there counts for the stop (for ERSOW, only in ersow_static_area).
  void score_paper_methods(bool at_stop, std::uint64_t visit) {
    for (auto& run : paper_methods_) {
      const auto& f = run->channel->peek();
      if (f.version == run->scored_version) continue;
      run->scored_version = f.version;
      if (!f.value.valid()) continue;
      ++run->fixes;
      const hal::Pose2 truth = world_->state_at(f.value.stamp).pose;
      run->stats.add(f.value.estimate, truth);
      if (at_stop && f.value.stamp >= settled_since_ && in_area(run->static_area, truth)) {
        run->at_stops.add(visit, f.value.estimate.pose, truth);
        run->by_waypoint[follower_->stop_waypoint()].add(visit, f.value.estimate.pose, truth);
        ++run->static_fixes;
      }
      // SAURO's ellipse (sec. 3): its semi-axes are the fix's standard deviations.
      if (f.value.method == localization::FixMethod::sauro_three_landmarks) {
        const double dx = f.value.estimate.pose.x_m - truth.x_m, dy = f.value.estimate.pose.y_m - truth.y_m;
        ++run->ellipses;
        if (dx * dx / f.value.estimate.cov(0, 0) + dy * dy / f.value.estimate.cov(1, 1) <= 1.0) ++run->inside_ellipse;
      }
    }
  }

  // The track for a plot: each compared estimate and the truth every sample interval, and
  // the landmarks of each new frame with the true pose at its capture.
  void record_track(const TickContext& ctx) {
    if (world_ && percepts_channel_ != nullptr) {
      const auto& p = percepts_channel_->peek();
      if (p.version != last_track_percepts_version_) {
        last_track_percepts_version_ = p.version;
        track_->add_percepts(p.value, std::chrono::duration<double>(p.value.capture_time - start_time_).count(),
                             world_->state_at(p.value.capture_time).pose, board_.field.model);
      }
    }
    if (!track_->due(ctx.tick)) return;
    for (std::size_t i = 0; i < compared_.size(); ++i) {
      const auto& e = compared_[i].channel->peek();
      if (!e.written()) return;  // the first ticks, before every method has published
      track_estimates_[i] = e.value;
    }
    const double t_s = static_cast<double>(ctx.tick * static_cast<std::uint64_t>(board_.base_period_us)) / 1e6;
    track_->add_sample(t_s, world_ ? world_->state_at(ctx.release).pose : hal::Pose2{}, track_estimates_);
  }

  // Each new percept against the world at the frame's capture time: was the ball in view
  // (its disc wholly inside the frame through the simulated camera's true lens, and big
  // enough for the pipeline's limits), was it found, how far off are its bearing and
  // distance, and was a ball reported where none was (not even a part of it in the frame).
  void score_percepts() {
    if (percepts_channel_ == nullptr) return;
    const auto& p = percepts_channel_->peek();
    if (p.version == last_percepts_version_ || p.value.outcome != vision::FrameOutcome::processed) return;
    last_percepts_version_ = p.version;
    const auto* camera = as<mocks::SimCamera>(devices_, "head_camera");
    if (camera == nullptr) return;
    const auto truth = world_->state_at(p.value.capture_time);
    const auto& role = board_.device("head_camera")->role_params;
    const bool on_head = role.boolean("on_head");
    const auto pose = mocks::camera_pose(truth.pose, {role.number("mount_forward_m"), role.number("mount_height_m")},
                                         on_head ? truth.head_pan_rad : 0.0,
                                         on_head ? truth.head_tilt_rad : hal::deg_to_rad(role.number("tilt_deg")));
    if (on_head) {
      const double dp = hal::wrap_angle(p.value.head.pan_rad - truth.head_pan_rad);
      const double dt = p.value.head.tilt_rad - truth.head_tilt_rad;
      ++truth_.head_scored;
      truth_.head_sq_sum += dp * dp + dt * dt;
    }
    const double r = board_.vision.number("ball_radius_m");
    const auto& k = camera->renderer().intrinsics();
    const auto at = mocks::to_camera_frame(pose, {truth.ball_m[0], truth.ball_m[1], r});
    // Whole in the frame, partly (cut by its edge: found or not, neither counts), or not at all.
    bool in_view = false, partly = false, blurred = false;
    if (const auto px = hal::project(k, at); px && at[2] > 0.0) {
      const double radius_px = k.fx * r / at[2];
      const double u = (*px)[0], v = (*px)[1];
      partly = u >= -radius_px && v >= -radius_px && u <= k.width - 1 + radius_px && v <= k.height - 1 + radius_px;
      // Big enough to be found: at least 6 pixels across, and its blob at least
      // ball_min_pixels after the 3x3 filter takes its rim (a smaller ball is found now and
      // then: sampling's grid can miss it, and YUYV's shared chroma blurs its colour).
      const auto& cfg = pipeline_->config();
      const double inner = radius_px - 1.0;
      const bool big_enough = radius_px >= 3.0 && std::numbers::pi * inner * inner >= cfg.ball_min_pixels &&
                              2.0 * radius_px >= cfg.sampling_step;
      const bool whole = u >= radius_px && v >= radius_px && u <= k.width - 1 - radius_px && v <= k.height - 1 - radius_px;
      // Smeared by the head's sweep over more than its radius, its colour is mostly the
      // background's: counted apart (the AVBSLS robot stops its head to look, sec. 3.2).
      blurred = big_enough && whole && camera->motion_blur_px(p.value.capture_time) > radius_px;
      in_view = big_enough && whole && !blurred;
    }
    const auto& ball = p.value.ball;
    if (!in_view) {
      if (!partly) truth_.ball_seen_out_of_view += ball.seen ? 1 : 0;
      truth_.ball_blurred += blurred ? 1 : 0;
      return;
    }
    ++truth_.ball_in_view;
    if (!ball.seen) return;
    ++truth_.ball_found_in_view;
    if (!ball.on_floor) return;
    const double c = std::cos(truth.pose.theta_rad), s = std::sin(truth.pose.theta_rad);
    const double dx = truth.ball_m[0] - truth.pose.x_m, dy = truth.ball_m[1] - truth.pose.y_m;
    const double x = c * dx + s * dy, y = -s * dx + c * dy;  // in the robot's frame
    const double db = hal::wrap_angle(ball.bearing_rad - std::atan2(y, x));
    const double dd = (ball.distance_m - std::hypot(x, y)) / std::hypot(x, y);
    ++truth_.ball_scored;
    truth_.ball_bearing_sq_sum += db * db;
    truth_.ball_distance_rel_sq_sum += dd * dd;
  }

  RunSummary summarize(double wall_s) const {
    RunSummary s;
    s.touchline_version = kVersion;
    s.board = board_.file;
    s.seed = options_.seed;
    s.time_mode = realtime_ ? "real" : "virtual";
    s.duration_s = static_cast<double>(exec_->ticks_run()) * static_cast<double>(board_.base_period_us) * 1e-6;
    s.wall_time_s = wall_s;
    s.base_period_us = board_.base_period_us;
    s.ticks = exec_->ticks_run();
    s.overruns = exec_->overruns();
    s.slips = exec_->slips();
    s.hyperperiod_ticks = exec_->hyperperiod_ticks();
    s.utilization = exec_->measured_utilization();
    s.budget_utilization = exec_->budget_utilization();
    const auto& lat = exec_->wakeup_latency();
    s.wakeup_latency = {lat.count(), lat.percentile_us(0.5), lat.percentile_us(0.99), lat.max_us(), lat.mean_us()};
    s.realtime_warnings = exec_->realtime_warnings();
    if (const auto& stop = exec_->stop_reason()) {
      s.stopped_by_overrun = stop->cause == executive::StopReason::Cause::overrun;
      s.stopped_on_request = stop->cause == executive::StopReason::Cause::request;
      s.stopped_task = stop->task;
      s.stopped_at_tick = stop->tick;
      s.stop_signal = stop->request_cause;
      s.stop_latency_ms = static_cast<double>(stop->request_to_safe_stop_ns) / 1e6;
    }
    for (auto id : exec_->execution_order()) {
      const auto& c = exec_->task_config(id);
      const auto& st = exec_->task_stats(id);
      TaskReport t;
      t.name = c.name;
      t.divisor = c.divisor;
      t.offset = c.offset;
      t.period_us = board_.base_period_us * c.divisor;
      t.rate_hz = 1e6 / static_cast<double>(t.period_us);
      t.thread = std::string(executive::to_string(c.thread));
      t.overrun_policy = std::string(executive::to_string(c.overrun));
      t.releases = st.releases;
      t.overruns = st.overruns;
      t.skipped_releases = st.skipped_releases;
      t.over_budget = st.over_budget;
      t.budget_us = c.budget.count() / 1000;
      t.exec_us_mean = st.exec_us_mean();
      t.exec_us_max = static_cast<double>(st.exec_ns_max) / 1e3;
      t.start_latency_p99_us = st.start_latency.percentile_us(0.99);
      t.start_latency_max_us = st.start_latency.max_us();
      // Trailing empty buckets are left out.
      const auto& b = st.exec_histogram.buckets();
      std::size_t used = b.size();
      while (used > 1 && b[used - 1] == 0) --used;
      for (std::size_t i = 0; i < used; ++i) {
        t.exec_histogram.push_back(b[i]);
        t.exec_histogram_upper_us.push_back(executive::ExecHistogram::bucket_upper_us(i));
      }
      s.tasks.push_back(std::move(t));
    }
    summarize_localization(s.localization);
    for (const auto& [role, device] : devices_) {
      const auto& h = device->health();
      DeviceReport d{role, board_.device(role)->backend, std::string(hal::to_string(device->kind())),
                     std::string(hal::to_string(h.state)), h.counters.operations, h.counters.errors,
                     h.counters.timeouts, h.last_error ? std::string(h.last_error->message()) : std::string()};
      s.devices.push_back(std::move(d));
    }
    for (const auto& e : health_log_) {
      const bool recovered = e.to == hal::HealthState::ok;
      s.health_events.push_back({hal::to_seconds(e.at), *health_watch_[e.device].role, std::string(hal::to_string(e.from)),
                                 std::string(hal::to_string(e.to)),
                                 recovered ? std::string()
                                 : e.error ? std::string(e.error->message())
                                           : std::string(e.note)});
    }
    s.health_events_dropped = health_events_dropped_;
    s.distance_driven_m = truth_.distance;
    s.laps = follower_ ? follower_->laps() : 0;
    if (follower_) summarize_route(s.route);
    s.wall_contacts = world_ ? world_->wall_contacts() : 0;
    s.robot_contact_s = world_ ? world_->robot_contact_s() : 0.0;
    s.world_history_misses = world_ ? world_->history_misses() : 0;
    const double tick_s = static_cast<double>(board_.base_period_us) * 1e-6;
    s.ball_held_s = static_cast<double>(truth_.ball_held_ticks) * tick_s;
    s.reverse_collision_s = static_cast<double>(truth_.reverse_collision_ticks) * tick_s;
    s.lift_off_s = static_cast<double>(truth_.lift_off_ticks) * tick_s;
    if (pipeline_) {
      const auto& c = pipeline_->counters();
      VisionReport& v = s.vision;
      v.enabled = true;
      v.frames = c.frames;
      v.processed = c.processed;
      v.wrong_format = c.wrong_format;
      v.no_head_angles = c.no_head_angles;
      v.ball_seen = c.ball_seen;
      v.goals_seen = c.goals_seen;
      v.corners_occluded = c.corners_occluded;
      v.poles_seen = c.poles_seen;
      v.poles_complete = c.poles_complete;
      v.beacons_seen = c.beacons_seen;
      v.scored = world_ != nullptr && as<mocks::SimCamera>(const_cast<Impl*>(this)->devices_, "head_camera") != nullptr;
      v.ball_in_view = truth_.ball_in_view;
      v.ball_found_in_view = truth_.ball_found_in_view;
      v.ball_seen_out_of_view = truth_.ball_seen_out_of_view;
      v.ball_blurred = truth_.ball_blurred;
      if (truth_.head_scored > 0) {
        v.head_angle_rmse_deg = hal::rad_to_deg(std::sqrt(truth_.head_sq_sum / static_cast<double>(truth_.head_scored)));
      }
      if (truth_.ball_scored > 0) {
        const auto n = static_cast<double>(truth_.ball_scored);
        v.ball_bearing_rmse_deg = hal::rad_to_deg(std::sqrt(truth_.ball_bearing_sq_sum / n));
        v.ball_distance_rel_rmse = std::sqrt(truth_.ball_distance_rel_sq_sum / n);
      }
    }
    if (omni_stage_) summarize_omni_vision(s.omni_vision);
    if (qr_reader_) summarize_front_codes(s.front_codes);
    if (strategy_) summarize_strategy(s);
    s.trace_hash = exec_->trace_hex();
    if (track_) s.track = track_->track();
    return s;
  }

  void summarize_front_codes(CodeReport& r) const {
    const auto& st = qr_reader_->stats();
    r.enabled = true;
    r.frames = st.frames;
    r.decoded = st.decoded;
    r.accepted = st.accepted;
    for (std::size_t e = 0; e < st.rejected.size(); ++e) {
      if (st.rejected[e] > 0) r.rejected[vision::name(static_cast<vision::PayloadError>(e))] = st.rejected[e];
    }
    for (const auto& run : paper_methods_) {
      if (const auto* m = dynamic_cast<const localization::SanbotMethod*>(run->method.get())) r.not_on_map = m->foreign_codes();
    }
  }

  void summarize_route(RouteReport& r) const {
    const auto& route = follower_->route();
    r.enabled = true;
    r.source = route.source;
    r.waypoints = route.waypoints.size();
    r.stop_waypoints = static_cast<std::uint64_t>(std::count_if(
        route.waypoints.begin(), route.waypoints.end(), [](const control::Waypoint& w) { return w.is_stop(); }));
    r.loop = route.loop;
    r.finished = follower_->finished();
    r.stops_made = follower_->stops_made();
    const auto& t = truth_.truth_at_stops;
    r.stops_measured = t.stops();
    r.landmark_turns = landmark_turns_;
    r.stop_position_error_mean_m = t.mean_position_error_m();
    r.stop_position_error_max_m = t.worst_position_error_m();
    r.stop_heading_error_max_deg = hal::rad_to_deg(t.worst_abs_dheading_rad());
    for (std::size_t i = 0; i < route.waypoints.size(); ++i) {
      const auto& w = route.waypoints[i];
      if (!(w.stop_s > 0.0)) continue;  // no time to stand: never measured
      const auto& truth = truth_.truth_by_waypoint[i];
      const auto& e = truth_.estimate_by_waypoint[i];
      RouteReport::Stop row;
      row.waypoint = i + 1;
      row.x_m = w.x_m;
      row.y_m = w.y_m;
      if (w.heading_rad) row.heading_deg = hal::rad_to_deg(*w.heading_rad);
      row.stop_s = w.stop_s;
      row.visits = truth.stops();
      row.truth_error_m = truth.mean_position_error_m();
      row.abs_dx_m = e.mean_abs_dx_m();
      row.abs_dy_m = e.mean_abs_dy_m();
      row.abs_dheading_deg = hal::rad_to_deg(e.mean_abs_dheading_rad());
      row.position_error_m = e.mean_position_error_m();
      for (const auto& run : paper_methods_) {
        const auto& m = run->by_waypoint[i];
        row.methods.push_back({run->name, m.stops(), m.mean_abs_dx_m(), m.mean_abs_dy_m(), m.mean_position_error_m()});
      }
      r.stops.push_back(row);
    }
  }

  void summarize_strategy(RunSummary& s) const {
    StrategyReport& r = s.strategy;
    r.enabled = true;
    r.kind = board_.strategy.string("kind");
    r.attack_goal = board_.strategy.string("attack_goal");
    r.planner = board_.strategy.string("planner");
    const auto& c = strategy_->counters();
    r.balls_taken = c.balls_taken;
    r.balls_lost = c.balls_lost;
    r.goals_believed = c.goals_believed;
    r.obstacle_stops = c.obstacle_stops;
    r.timeouts = c.timeouts;
    r.stalls = c.stalls;
    r.no_progress = c.no_progress;
    r.stalls_held = truth_.stalls_held;
    for (std::size_t i = 0; i < behaviour::kBallBlasterStates; ++i) {
      r.states.push_back({std::string(behaviour::to_string(static_cast<behaviour::BallBlasterState>(i))), c.entered[i],
                          c.seconds[i]});
    }
    r.final_state = std::string(behaviour::to_string(strategy_->state()));
    if (!world_) return;
    const std::size_t attacked = attack_goal_index(board_);
    for (const auto& e : world_->goal_events()) {
      if (e.goal != attacked) continue;
      r.goal_times_s.push_back(hal::to_seconds(e.time - world_->config().start));
    }
    r.goals = r.goal_times_s.size();
    r.own_goals = world_->goals() - r.goals;
    if (r.goals > 0) r.seconds_per_goal = s.duration_s / static_cast<double>(r.goals);
  }

  void summarize_localization(LocalizationReport& l) const {
    l.method = board_.localization.string("method");
    const bool has_stops = follower_ && std::any_of(follower_->route().waypoints.begin(), follower_->route().waypoints.end(),
                                                    [](const control::Waypoint& w) { return w.is_stop(); });
    const auto score = [has_stops](const std::string& name, const localization::ErrorStatistics& e,
                                   const localization::StopErrorStatistics& at_stops) {
      MethodScore m;
      m.name = name;
      m.samples = e.samples();
      m.position_rmse_m = e.position_rmse_m();
      m.position_error_max_m = e.position_error_max_m();
      m.heading_rmse_deg = hal::rad_to_deg(e.heading_rmse_rad());
      m.within_10cm = e.within_10cm();
      m.within_30cm = e.within_30cm();
      m.nees_samples = e.nees_samples();
      m.nees_mean = e.nees_mean();
      m.nees_within_95 = e.nees_within_95();
      m.correct_block_rate = e.correct_block_rate();
      m.centred_block_rate = e.centred_block_rate();
      if (has_stops) {
        m.at_stops = MethodScore::AtStops{at_stops.stops(), at_stops.mean_abs_dx_m(), at_stops.mean_abs_dy_m(),
                                          hal::rad_to_deg(at_stops.mean_abs_dheading_rad()),
                                          at_stops.mean_position_error_m()};
      }
      return m;
    };
    const MethodScore top = score(l.method, truth_.estimate, truth_.estimate_at_stops);
    l.samples = top.samples;
    l.position_rmse_m = top.position_rmse_m;
    l.position_error_max_m = top.position_error_max_m;
    l.heading_rmse_deg = top.heading_rmse_deg;
    l.within_10cm = top.within_10cm;
    l.within_30cm = top.within_30cm;
    l.nees_mean = top.nees_mean;
    l.nees_within_95 = top.nees_within_95;
    const auto& final_estimate = estimate_channel_->peek().value;
    l.final_sigma_x_m = std::sqrt(std::max(0.0, final_estimate.cov(0, 0)));
    l.final_sigma_y_m = std::sqrt(std::max(0.0, final_estimate.cov(1, 1)));
    // Without a world (a replay) there is nothing to score against; the filter's own
    // counts are still its own.
    if (world_) l.methods.push_back(top);
    if (world_ && fused_) l.methods.push_back(score("odometry", truth_.odometry, truth_.odometry_at_stops));
    if (localizer_) {
      const auto& c = localizer_->counters();
      if (world_) {
        l.methods[0].fixes =
            c.compass.accepted + c.goal_corners.accepted + c.poles.accepted + c.fixes.accepted + c.candidates.accepted;
      }
      if (world_ && ballblaster_channel_) {
        MethodScore b = score("ballblaster", truth_.ballblaster, truth_.ballblaster_at_stops);
        b.fixes = c.ballblaster_corners.accepted;
        b.offered = c.ballblaster_corners.offered;
        l.methods.push_back(b);
      }
      for (const auto& run : paper_methods_) {
        if (!world_) break;
        MethodScore m = score(run->name, run->stats, run->at_stops);
        m.fixes = run->fixes;
        m.offered = run->attempts;
        if (run->ellipses > 0) {
          m.ellipse_coverage = static_cast<double>(run->inside_ellipse) / static_cast<double>(run->ellipses);
        }
        if (run->static_area) m.static_fixes = run->static_fixes;
        if (const auto* e = dynamic_cast<const localization::ErsowMethod*>(run->method.get())) {
          const auto& k = e->counters();
          m.corner_matching = MethodScore::CornerMatching{k.frames,          k.corners_seen,      k.corners_matched,
                                                          k.corners_ambiguous, k.corners_unmatched, k.frames_with_pair};
        }
        l.methods.push_back(m);
      }
      FusedReport& r = l.fused;
      r.enabled = true;
      r.odometry_steps = c.odometry_steps;
      r.odometry_steps_lost = c.odometry_steps_lost;
      r.frames = c.frames;
      r.frames_missed = c.frames_missed;
      r.compass_offered = c.compass.offered;
      r.compass_accepted = c.compass.accepted;
      r.goal_corners_offered = c.goal_corners.offered;
      r.goal_corners_accepted = c.goal_corners.accepted;
      r.poles_offered = c.poles.offered;
      r.poles_accepted = c.poles.accepted;
      r.fixes_offered = c.fixes.offered;
      r.fixes_accepted = c.fixes.accepted;
      r.candidates_offered = c.candidates.offered;
      r.candidates_accepted = c.candidates.accepted;
      if (const auto* one = localizer_->filter()) {
        r.gated = one->counters().gated;
        r.late = one->counters().late;
        r.too_old = one->counters().too_old;
        r.widened = one->counters().widened;
        r.stalls_discounted = one->counters().travel_discounted;
        r.travel_discounted_m = one->counters().travel_discounted_m;
      }
      if (const auto* multi = localizer_->multi_hypothesis()) {
        r.multi_hypothesis = true;
        r.hypotheses = multi->hypotheses();
        r.spawned = multi->counters().spawned;
        r.merged = multi->counters().merged;
        r.pruned = multi->counters().pruned;
        r.validity = multi->validity();
        r.goal_pair_fixes_offered = c.goal_pair_fixes.offered;
        r.goal_pair_fixes_accepted = c.goal_pair_fixes.accepted;
      }
      const auto h = localizer_->health();
      r.health = std::string(hal::to_string(h.state));
      r.health_message = std::string(h.message);
    }
  }

  const Board& board_;
  RunOptions options_;
  bool realtime_ = false;
  std::unique_ptr<hal::Clock> clock_;
  std::unique_ptr<hal::Clock> device_clock_;
  std::unique_ptr<mocks::SimWorld> world_;
  std::unique_ptr<recording::Recorder> recorder_;  // --record; outlives the devices that write to it
  std::map<std::string, std::unique_ptr<hal::Device>> devices_;
  std::unique_ptr<Executive> exec_;
  std::vector<std::string> adjustments_;

  std::unique_ptr<localization::WheelOdometry> odometry_;
  bool fused_ = false;  // [localization] method = "fused"
  std::unique_ptr<localization::RobotLocalizer> localizer_;
  localization::OdometrySteps odometry_steps_;  // the odometry task's
  executive::Channel<localization::OdometrySteps>* odometry_steps_channel_ = nullptr;
  executive::Writer<localization::OdometrySteps> steps_writer_;
  executive::Reader<localization::OdometrySteps> steps_reader_;
  executive::Reader<hal::CompassSample> compass_reader_;
  executive::Reader<vision::Percepts> percepts_reader_;
  executive::Channel<PoseEstimate>* odometry_channel_ = nullptr;
  executive::Channel<hal::CompassSample>* compass_channel_ = nullptr;
  executive::Channel<hal::Pose2>* correction_channel_ = nullptr;  // fused: estimate = correction o odometry
  executive::Writer<hal::Pose2> correction_writer_;
  executive::Reader<hal::Pose2> correction_reader_;
  executive::Channel<PoseEstimate>* ballblaster_channel_ = nullptr;  // compare = ["ballblaster"]
  executive::Writer<PoseEstimate> ballblaster_writer_;
  std::unique_ptr<control::PathFollower> follower_;
  std::unique_ptr<behaviour::BallBlasterStrategy> strategy_;
  std::unique_ptr<hal::WheelKinematics> strategy_kinematics_;
  executive::Reader<PoseEstimate> strategy_pose_reader_;
  executive::Reader<hal::Pose2> strategy_correction_reader_;
  executive::Reader<vision::Percepts> strategy_percepts_reader_;
  executive::Reader<hal::DigitalSample> strategy_ball_reader_;
  executive::Reader<hal::RangeSample> strategy_range_reader_;
  executive::Reader<hal::PanTiltState> strategy_head_reader_;
  executive::Channel<hal::RangeSample>* range_channel_ = nullptr;
  executive::Channel<hal::PanTiltState>* head_state_channel_ = nullptr;
  executive::Channel<behaviour::HeadRequest>* head_request_channel_ = nullptr;  // with a strategy task
  // The strategy's stalls, to the fused filter (with a strategy task and the fused method).
  executive::Channel<behaviour::Stall>* stall_channel_ = nullptr;
  executive::Writer<behaviour::Stall> stall_writer_;
  executive::Reader<behaviour::Stall> localization_stall_reader_;
  std::uint64_t stalls_published_ = 0;
  std::uint64_t stalls_discounted_ = 0;
  double sonar_min_m_ = 0.0;
  executive::Writer<behaviour::HeadRequest> head_request_writer_;
  executive::Reader<behaviour::HeadRequest> head_request_reader_;
  bool head_looking_ = false;  // the head task follows a look request
  std::unique_ptr<behaviour::LandmarkSearch> landmark_search_;  // [head] mode = "landmark_search"
  executive::Reader<vision::Percepts> head_percepts_reader_;
  executive::Reader<PoseEstimate> head_pose_reader_;  // [head] mode = "beacons"
  executive::Reader<hal::Pose2> head_correction_reader_;
  executive::Sample<behaviour::HeadRequest> landmark_look_;
  std::array<double, 2> head_goal_{};
  std::size_t sweep_index_ = 0;

  executive::Writer<PoseEstimate> odom_writer_;
  executive::Reader<PoseEstimate> motion_reader_;
  executive::Writer<hal::WheelSpeeds> command_writer_;
  executive::Reader<PoseEstimate> localization_reader_;
  executive::Writer<PoseEstimate> estimate_writer_;
  executive::Writer<hal::CompassSample> compass_writer_;
  executive::Writer<hal::DigitalSample> ball_writer_;
  executive::Writer<hal::RangeSample> range_writer_;
  executive::Writer<hal::PanTiltState> head_writer_;
  executive::Writer<vision::HeadHistory> head_history_writer_;
  executive::Channel<vision::HeadHistory>* head_history_channel_ = nullptr;
  executive::Reader<vision::HeadHistory> head_history_reader_;
  vision::HeadHistory head_history_;  // the head task's own; published each head read
  std::unique_ptr<vision::FramePipeline> pipeline_;
  vision::Percepts percepts_;  // the camera task's, filled in place
  executive::Writer<vision::Percepts> percept_writer_;
  executive::Channel<vision::Percepts>* percepts_channel_ = nullptr;
  std::uint64_t last_percepts_version_ = 0;
  executive::Channel<PoseEstimate>* estimate_channel_ = nullptr;
  executive::Channel<hal::DigitalSample>* ball_channel_ = nullptr;
  executive::Writer<hal::DigitalSample> reverse_collision_writer_;
  executive::Writer<hal::DigitalSample> lift_off_writer_;
  executive::Channel<hal::DigitalSample>* reverse_collision_channel_ = nullptr;  // when a channel means it
  executive::Channel<hal::DigitalSample>* lift_off_channel_ = nullptr;
  std::vector<std::size_t> ball_held_lines_, reverse_collision_lines_, lift_off_lines_;  // channels by meaning

  Truth truth_;
  std::uint64_t last_estimate_version_ = 0;
  std::uint64_t settled_visit_ = 0;  // the stop the robot settled at last, and since when
  hal::Timestamp settled_since_{};
  // A paper method of [localization] compare: its attempts in the localization task, its
  // fixes scored by the monitor.
  struct PaperMethodRun {
    std::string name;
    std::unique_ptr<localization::PaperMethod> method;
    bool fuse = false;  // [localization] fuse names it
    executive::Channel<localization::PoseFix>* channel = nullptr;
    executive::Writer<localization::PoseFix> writer;
    std::uint64_t attempts = 0;
    std::uint64_t fixes = 0;
    std::uint64_t scored_version = 0;
    localization::ErrorStatistics stats;
    localization::StopErrorStatistics at_stops;
    std::vector<localization::StopErrorStatistics> by_waypoint;  // sized to the route before the run
    std::uint64_t ellipses = 0, inside_ellipse = 0;               // three-landmark SAURO fixes
    std::optional<std::array<double, 4>> static_area;  // ERSOW: where its static fixes count
    std::uint64_t static_fixes = 0;
  };
  std::vector<std::unique_ptr<PaperMethodRun>> paper_methods_;
  std::uint64_t method_percepts_version_ = 0;  // the frame the paper methods were last given
  std::uint64_t method_omni_version_ = 0;      // and the omni frame
  std::uint64_t method_codes_version_ = 0;     // and the front camera's codes
  // The omni_candidates and front_camera tasks (SanBot), and the motion task's turns.
  std::unique_ptr<vision::OmniCandidateFinder> candidate_finder_;
  vision::OmniCandidatePercepts omni_candidates_;
  executive::Channel<vision::OmniCandidatePercepts>* omni_candidates_channel_ = nullptr;
  executive::Writer<vision::OmniCandidatePercepts> omni_candidates_writer_;
  executive::Reader<vision::OmniCandidatePercepts> front_candidates_reader_, motion_candidates_reader_,
      localization_candidates_reader_;
  std::unique_ptr<vision::QrLandmarkReader> qr_reader_;
  hal::CameraIntrinsics front_lens_;
  vision::FrontCodePercepts front_codes_;
  executive::Channel<vision::FrontCodePercepts>* front_codes_channel_ = nullptr;
  executive::Writer<vision::FrontCodePercepts> front_codes_writer_;
  executive::Reader<vision::FrontCodePercepts> front_codes_reader_;
  executive::Channel<hal::WheelSpeeds>* wheel_command_channel_ = nullptr;
  executive::Reader<hal::WheelSpeeds> front_command_reader_;
  std::optional<hal::Timestamp> front_still_since_;  // the first zero wheel command of this stand
  static constexpr auto kStillAfter = std::chrono::milliseconds(150);
  static constexpr int kMaxTurnsPerStop = 3;
  double turn_to_landmarks_rad_ = 0.0;
  std::uint64_t turn_stop_ = 0;
  int turns_this_stop_ = 0;
  hal::Timestamp not_holding_since_{};
  std::uint64_t landmark_turns_ = 0;

  // The omni_camera task (add_omni_camera_task) and its percepts' scoring.
  std::unique_ptr<vision::OmniLCornerStage> omni_stage_;
  std::optional<OmniCameraModel> omni_model_;
  vision::OmniPercepts omni_percepts_;  // the task's, filled in place
  executive::Writer<vision::OmniPercepts> omni_writer_;
  executive::Reader<vision::OmniPercepts> omni_percepts_reader_;  // the localization task's
  executive::Channel<vision::OmniPercepts>* omni_percepts_channel_ = nullptr;
  struct OmniTruth {
    std::uint64_t last_version = 0;
    std::uint64_t frames = 0, processed = 0, corners = 0, in_view = 0, found = 0;
    double pixel_sq_sum = 0.0, floor_sq_sum = 0.0;
  } omni_truth_;
  struct Compared {
    std::string name;
    executive::Channel<PoseEstimate>* channel = nullptr;
    localization::ErrorStatistics* stats = nullptr;
    localization::StopErrorStatistics* at_stops = nullptr;
  };
  std::vector<Compared> compared_;
  hal::Timestamp start_time_{};
  // The health timeline (virtual time): each device's last state, and the changes.
  struct HealthWatch {
    const std::string* role;
    const hal::Device* device;  // nullptr: the localization filter (localizer_)
    hal::HealthState last;
  };
  struct HealthChange {
    hal::Duration at;
    std::size_t device;
    hal::HealthState from, to;
    std::optional<hal::Error> error;
    std::string_view note;  // the filter's message (static text)
  };
  static inline const std::string kLocalizationRole = "localization";
  static constexpr std::size_t kHealthEventRoom = 1024;
  std::vector<HealthWatch> health_watch_;
  std::vector<HealthChange> health_log_;
  std::uint64_t health_events_dropped_ = 0;
  std::unique_ptr<TrackRecorder> track_;  // with RunOptions::keep_track
  std::vector<PoseEstimate> track_estimates_;
  std::uint64_t last_track_percepts_version_ = 0;

  struct OverrunNote {
    const char* task = nullptr;  // the executive's own copy of the name: stable
    std::uint64_t tick = 0;
    std::uint64_t count = 0;
  };
  std::array<OverrunNote, 32> overrun_log_{};
  std::size_t overrun_log_count_ = 0;
  std::uint64_t overrun_log_lost_ = 0;


};

Robot::Robot(const Board& board, const RunOptions& options) {
  try {
    impl_ = std::make_unique<Impl>(board, options);
  } catch (const std::invalid_argument& e) {
    // A model (world, odometry, path) refused its configuration.
    throw RunError(e.what());
  } catch (const executive::ScheduleError& e) {
    throw RunError(std::string("schedule: ") + e.what());
  }
}

Robot::~Robot() = default;

void Robot::start() {
  try {
    impl_->start();
  } catch (const executive::ScheduleError& e) {
    throw RunError(std::string("schedule: ") + e.what());
  }
}

bool Robot::run_ticks(std::uint64_t n) { return impl_->run_ticks(n); }
RunSummary Robot::finish(double wall_time_s) { return impl_->finish(wall_time_s); }
std::uint64_t Robot::ticks_for(double duration_s) const { return impl_->ticks_for(duration_s); }
std::array<std::uint32_t, 2> Robot::render_view(const std::string& role, const hal::Pose2& robot, double pan_rad,
                                                double tilt_rad, std::vector<std::uint8_t>& rgb) const {
  return impl_->render_view(role, robot, pan_rad, tilt_rad, rgb);
}

std::optional<mocks::SimWorldState> Robot::world_state() const { return impl_->world_state(); }
std::optional<localization::PoseEstimate> Robot::estimate() const { return impl_->estimate(); }

RunSummary run_robot(const Board& board, const RunOptions& options) {
  if (!(options.duration_s > 0.0)) throw RunError("the duration must be positive");
  Robot robot(board, options);
  robot.start();
  const std::uint64_t total = robot.ticks_for(options.duration_s);
  const auto wall_begin = std::chrono::steady_clock::now();
  const std::uint64_t chunk = std::max<std::uint64_t>(1, total / 100);
  for (std::uint64_t done = 0; done < total;) {
    const std::uint64_t n = std::min(chunk, total - done);
    if (!robot.run_ticks(n)) break;  // stopped by an overrun; the summary says so
    done += n;
    if (options.progress) options.progress(static_cast<double>(done) / static_cast<double>(total));
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_begin).count();
  return robot.finish(wall);
}

}  // namespace touchline::boards
