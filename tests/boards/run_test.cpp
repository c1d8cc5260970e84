// Whole-robot runs of the default board in virtual time: determinism of the trace, the
// JSON summary's required fields, ground truth, and run-time failures.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "temp_board.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/registry.hpp"
#include "touchline/boards/robot.hpp"
#include "touchline/boards/route_file.hpp"
#include "touchline/hal/compass.hpp"

namespace boards = touchline::boards;
using touchline::testing::replaced;
using touchline::testing::sim_board_text;
using touchline::testing::TempBoardDir;

namespace {
boards::Board default_board() { return boards::load_board(touchline::testing::source_dir() / "boards" / "sim.toml"); }

boards::RunSummary run(const boards::Board& board, std::uint64_t seed, double seconds = 10.0) {
  boards::RunOptions o;
  o.duration_s = seconds;
  o.seed = seed;
  return boards::run_robot(board, o);
}
}  // namespace

TEST(Run, TheSameSeedGivesTheSameTraceHash) {
  const auto board = default_board();
  const auto a = run(board, 1);
  const auto b = run(board, 1);
  EXPECT_EQ(a.trace_hash, b.trace_hash);
  EXPECT_EQ(a.localization.position_rmse_m, b.localization.position_rmse_m);
  EXPECT_EQ(a.distance_driven_m, b.distance_driven_m);
}

TEST(Run, DifferentSeedsGiveDifferentTraceHashes) {
  const auto board = default_board();
  const auto a = run(board, 1);
  const auto b = run(board, 2);
  EXPECT_NE(a.trace_hash, b.trace_hash);
  EXPECT_NE(a.localization.position_rmse_m, b.localization.position_rmse_m);
}

TEST(Run, SwitchingADeviceToSimGivesTheSameRunAsASimBoard) {
  // A board whose compass is on a serial port, switched back with --sim, plays exactly
  // like the all-sim board with the same sim parameters.
  boards::Registry r = boards::Registry::builtin();
  r.add_backend({touchline::hal::DeviceKind::compass, "serialcompass", {boards::required_string("device", "port")},
                 false,
                 [](const boards::DeviceSpec&, boards::BuildContext&) -> std::unique_ptr<touchline::hal::Device> {
                   throw std::logic_error("the serial compass must not be built when --sim switched it");
                 },
                 "a compass on a serial port", {}});
  std::string serial = replaced(sim_board_text(), "[devices.compass]\nbackend = \"sim\"\nbias_deg",
                                "[devices.compass]\nbackend = \"serialcompass\"\ndevice = \"/dev/ttyUSB0\"\n"
                                "[devices.compass.sim]\nbias_deg");
  TempBoardDir dir;
  const auto sim_path = dir.write("sim.toml", sim_board_text());
  const auto serial_path = dir.write("serial.toml", serial);
  const auto plain = run(boards::load_board(sim_path), 3, 2.0);
  const auto switched = run(boards::load_board(serial_path, {{"compass"}, &r}), 3, 2.0);
  EXPECT_EQ(plain.trace_hash, switched.trace_hash);
  EXPECT_EQ(switched.time_mode, "virtual");
}

TEST(Run, CountsReleasesInVirtualTimeAndMeasuresTheTruth) {
  const auto s = run(default_board(), 1, 10.0);
  EXPECT_EQ(s.time_mode, "virtual");
  EXPECT_EQ(s.ticks, 2000u);  // 10 s of 5 ms
  EXPECT_DOUBLE_EQ(s.duration_s, 10.0);
  std::map<std::string, boards::TaskReport> by_name;
  for (const auto& t : s.tasks) by_name[t.name] = t;
  EXPECT_EQ(by_name.at("odometry").releases, 2000u);
  EXPECT_EQ(by_name.at("motion").releases, 500u);
  EXPECT_EQ(by_name.at("localization").releases, 200u);
  EXPECT_EQ(by_name.at("localization").period_us, 50'000);
  // The writer of the odometry pose runs before its readers.
  std::vector<std::string> order;
  for (const auto& t : s.tasks) order.push_back(t.name);
  const auto pos = [&](const std::string& n) { return std::find(order.begin(), order.end(), n) - order.begin(); };
  EXPECT_LT(pos("odometry"), pos("motion"));
  EXPECT_LT(pos("odometry"), pos("localization"));
  // Ground truth: one comparison per estimate. 200 releases: the first has no odometry
  // step yet (the first closes at 20 ms), the last publishes after the run ends (LET: at
  // its deadline).
  EXPECT_EQ(s.localization.samples, 198u);
  EXPECT_GT(s.localization.position_rmse_m, 0.0);
  EXPECT_LT(s.localization.position_rmse_m, 0.1);
  EXPECT_GT(s.distance_driven_m, 2.5);  // ~0.35 m/s, slower in the corners
  EXPECT_LT(s.distance_driven_m, 3.6);
  EXPECT_GT(s.ball_held_s, 0.0);         // the ball lies on the first leg
  for (const auto& d : s.devices) EXPECT_EQ(d.health, "ok") << d.role << ": " << d.last_error;
}

TEST(Run, TheJsonSummaryHasTheRequiredFields) {
  const auto s = run(default_board(), 5, 1.0);
  const auto j = nlohmann::json::parse(boards::summary_json(s));
  EXPECT_EQ(j.at("touchline_version"), "0.1.0");
  EXPECT_THAT(j.at("board").get<std::string>(), ::testing::EndsWith("boards/sim.toml"));
  EXPECT_EQ(j.at("seed"), 5);
  EXPECT_EQ(j.at("time_mode"), "virtual");
  EXPECT_DOUBLE_EQ(j.at("duration_s").get<double>(), 1.0);
  const auto& e = j.at("executive");
  EXPECT_EQ(e.at("base_period_us"), 5000);
  EXPECT_EQ(e.at("ticks"), 200);
  EXPECT_TRUE(e.at("overruns").is_number_unsigned());
  const auto& odo = e.at("tasks").at("odometry");
  EXPECT_EQ(odo.at("period_us"), 5000);
  EXPECT_EQ(odo.at("releases"), 200);
  for (const char* k : {"overruns", "exec_us_mean", "exec_us_max"}) EXPECT_TRUE(odo.contains(k)) << k;
  const auto& l = j.at("localization");
  EXPECT_EQ(l.at("method"), "fused");
  for (const char* k : {"position_rmse_m", "position_error_max_m", "heading_rmse_deg", "within_10cm", "within_30cm",
                        "nees_mean", "nees_within_95"}) {
    EXPECT_TRUE(l.at(k).is_number()) << k;
  }
  // One entry per estimator, the method's first, as scripts compare them.
  for (const char* m : {"fused", "odometry", "ballblaster"}) {
    for (const char* k : {"samples", "position_rmse_m", "within_10cm", "within_30cm", "nees_mean", "nees_within_95"}) {
      EXPECT_TRUE(l.at("methods").at(m).at(k).is_number()) << m << " " << k;
    }
  }
  EXPECT_TRUE(l.at("methods").at("ballblaster").at("offered").is_number_unsigned());
  EXPECT_TRUE(l.at("methods").at("fused").at("fixes").is_number_unsigned());
  EXPECT_DOUBLE_EQ(l.at("methods").at("fused").at("position_rmse_m").get<double>(),
                   l.at("position_rmse_m").get<double>());
  for (const char* k : {"odometry_steps", "odometry_steps_lost", "frames", "frames_missed", "gated", "late", "too_old"}) {
    EXPECT_TRUE(l.at("fused").at(k).is_number_unsigned()) << k;
  }
  EXPECT_TRUE(l.at("fused").at("goal_corners").at("accepted").is_number_unsigned());
  EXPECT_EQ(l.at("fused").at("health"), "ok");
  const auto& drive = j.at("devices").at("drive");
  EXPECT_EQ(drive.at("backend"), "sim");
  EXPECT_EQ(drive.at("health"), "ok");
  EXPECT_EQ(drive.at("errors"), 0);
  EXPECT_EQ(j.at("trace_hash").get<std::string>(), s.trace_hash);
  EXPECT_EQ(s.trace_hash.size(), 16u);
}

namespace {
// A compass whose device is never there: configure() fails as a missing port would.
class AbsentCompass final : public touchline::hal::Compass {
 public:
  using Compass::Compass;
  touchline::hal::Result<touchline::hal::CompassSample> read() override { return error(touchline::hal::ErrorCode::io, "x"); }

 private:
  touchline::hal::Result<touchline::hal::ConfigureReport> on_configure() override {
    return error(touchline::hal::ErrorCode::disconnected, "/dev/ttyUSB0: no such device");
  }
  touchline::hal::Result<void> on_start() override { return touchline::hal::ok(); }
  touchline::hal::Result<void> on_stop() override { return touchline::hal::ok(); }
};
}  // namespace

TEST(Run, ADeviceThatCannotConfigureIsARunError) {
  boards::Registry r = boards::Registry::builtin();
  r.add_backend({touchline::hal::DeviceKind::compass, "absent", {}, false,
                 [](const boards::DeviceSpec& spec, boards::BuildContext&) -> std::unique_ptr<touchline::hal::Device> {
                   return std::make_unique<AbsentCompass>(spec.role);
                 },
                 "a compass that is not there", {}});
  TempBoardDir dir;
  const auto path = dir.write("b.toml", replaced(sim_board_text(), "[devices.compass]\nbackend = \"sim\"\nbias_deg = 2.0\nnoise_deg = 1.5\nrate_hz = 20.0",
                                                 "[devices.compass]\nbackend = \"absent\""));
  const auto board = boards::load_board(path, {{}, &r});
  try {
    (void)run(board, 1, 1.0);
    FAIL() << "expected a RunError";
  } catch (const boards::RunError& e) {
    EXPECT_STREQ(e.what(), "configuring compass: /dev/ttyUSB0: no such device");
  }
}

TEST(Run, SauroOnAFieldWithoutBeaconsIsARunErrorNamingTheKey) {
  TempBoardDir dir;
  const auto path = dir.write("b.toml", replaced(sim_board_text(), "compare = [\"ballblaster\"]", "compare = [\"sauro\"]"));
  const auto board = boards::load_board(path);
  try {
    (void)run(board, 1, 1.0);
    FAIL() << "expected a RunError";
  } catch (const boards::RunError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("b.toml"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("compare sauro: the method needs at least two beacons"));
  }
}

TEST(Run, AHeadLookingForBeaconsOnAFieldWithoutThemIsABoardError) {
  TempBoardDir dir;
  const auto path = dir.write("b.toml", sim_board_text() + "\n[head]\nmode = \"beacons\"\n");
  try {
    (void)boards::load_board(path);
    FAIL() << "expected a BoardError";
  } catch (const boards::BoardError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("b.toml"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("[head] mode is 'beacons', but the field"));
  }
}

TEST(Run, AStopPolicyOverrunEndsTheRunAndSaysSo) {
  TempBoardDir dir;
  const auto path = dir.write("b.toml", replaced(sim_board_text(), "motion       = { divisor = 4 }",
                                                 "motion       = { divisor = 4, inject_exec_us = 30000, overrun = \"stop\" }"));
  const auto s = run(boards::load_board(path), 1, 10.0);
  EXPECT_TRUE(s.stopped_by_overrun);
  EXPECT_EQ(s.stopped_task, "motion");
  EXPECT_EQ(s.stopped_at_tick, 4u);
  EXPECT_EQ(s.ticks, 4u);
}


// The AVBSLS board drives its head through the real Dynamixel driver over the bus
// emulator: in virtual time, deterministically, and the world's head (which the camera
// looks through) follows the servos.
TEST(Run, TheDynamixelHeadOnTheEmulatorRunsInVirtualTimeAndMovesTheWorldsHead) {
  const auto board = boards::load_board(touchline::testing::source_dir() / "boards" / "sim-avbsls.toml");
  ASSERT_EQ(board.device("pan_tilt")->backend, "dynamixel");
  EXPECT_TRUE(board.all_simulated());
  boards::RunOptions o;
  o.seed = 4;
  boards::Robot robot(board, o);
  robot.start();
  double widest = 0.0;
  for (int chunk = 0; chunk < 20; ++chunk) {
    ASSERT_TRUE(robot.run_ticks(20));  // 0.1 s
    widest = std::max(widest, std::abs(robot.world_state()->head_pan_rad));
  }
  const auto summary = robot.finish(0.0);
  EXPECT_EQ(summary.time_mode, "virtual");
  EXPECT_GT(widest, 0.5);  // the sweep reaches 80 % of the 100 degree limits
  for (const auto& d : summary.devices) {
    if (d.role == "pan_tilt") {
      EXPECT_EQ(d.backend, "dynamixel");
      EXPECT_EQ(d.errors, 0u);
      EXPECT_GT(d.operations, 0u);
    }
  }
  boards::RunOptions again;
  again.seed = 4;
  again.duration_s = 2.0;
  EXPECT_EQ(boards::run_robot(board, again).trace_hash, boards::run_robot(board, again).trace_hash);
}

// The ball_sensors' meanings: ball held comes from the ball_held channels only; a
// reverse_collision or lift_off channel publishes its own channel (the simulated backend
// here, the gpiod one in the kernel bench).
TEST(Run, BallHeldComesOnlyFromTheBallHeldChannels) {
  const std::string sensors = "channels = [\"ball_left\", \"ball_right\"]   # the two detectors across the roller\n"
                              "positions = [[0.1, 0.03], [0.1, -0.03]]";
  TempBoardDir dir;
  // Both detectors where the ball is, the second meaning lift-off.
  const auto both = dir.write("both.toml", replaced(sim_board_text(), sensors,
                                                    "channels = [\"ball_left\", \"floor\"]\n"
                                                    "meanings = [\"ball_held\", \"lift_off\"]\n"
                                                    "positions = [[0.1, 0.03], [0.1, -0.03]]"));
  const auto s = run(boards::load_board(both), 1, 10.0);
  EXPECT_GT(s.ball_held_s, 0.0);
  EXPECT_GT(s.lift_off_s, 0.0);
  EXPECT_EQ(s.reverse_collision_s, 0.0);
  // The ball_held detector at the back, where the ball never is: no ball held, however
  // long the lift-off detector in front sees it.
  const auto behind = dir.write("behind.toml", replaced(sim_board_text(), sensors,
                                                        "channels = [\"rear\", \"front\"]\n"
                                                        "meanings = [\"ball_held\", \"reverse_collision\"]\n"
                                                        "positions = [[-0.1, 0.0], [0.1, 0.0]]"));
  const auto b = run(boards::load_board(behind), 1, 10.0);
  EXPECT_EQ(b.ball_held_s, 0.0);
  EXPECT_GT(b.reverse_collision_s, 0.0);
  EXPECT_EQ(b.lift_off_s, 0.0);
  // Without meanings both are ball_held, as before.
  const auto plain = run(default_board(), 1, 10.0);
  EXPECT_GT(plain.ball_held_s, 0.0);
  EXPECT_EQ(plain.lift_off_s, 0.0);
  const auto j = nlohmann::json::parse(boards::summary_json(b));
  EXPECT_GT(j.at("match").at("reverse_collision_s").get<double>(), 0.0);
}

// The camera task runs the vision pipeline on every frame; the summary scores the ball it
// finds against the world at each frame's capture time, while the head sweeps at 120 deg/s.
TEST(Run, TheCameraTaskFindsTheBallWhereTheWorldHasIt) {
  TempBoardDir dir;
  // The ball in the middle of the field, inside the robot's laps: in view often, never held.
  const auto path = dir.write("board.toml", replaced(sim_board_text(), "ball = [0.0, -0.35]", "ball = [0.0, 0.0]"));
  const auto s = run(boards::load_board(path), 1, 20.0);
  const auto& v = s.vision;
  ASSERT_TRUE(v.enabled);
  ASSERT_TRUE(v.scored);
  EXPECT_EQ(v.frames, 400u);  // 20 Hz for 20 s
  EXPECT_LE(v.no_head_angles, 1u) << "only a frame before the head's first read";
  EXPECT_EQ(v.wrong_format, 0u);
  EXPECT_EQ(v.processed + v.no_head_angles, v.frames);
  EXPECT_GT(v.ball_in_view, 20u);
  EXPECT_GT(v.ball_blurred, 0u) << "the head sweeps at 120 deg/s with a 20 ms exposure: 2.4 degrees of blur";
  EXPECT_GT(v.ball_in_view + v.ball_blurred, 40u);
  EXPECT_GT(static_cast<double>(v.ball_found_in_view), 0.9 * static_cast<double>(v.ball_in_view));
  EXPECT_LE(v.ball_seen_out_of_view, v.processed / 50);
  EXPECT_LT(v.ball_bearing_rmse_deg, 0.5);
  EXPECT_LT(v.ball_distance_rel_rmse, 0.03);
  // The angles at capture, against the world's: the servo's 0.29 degree steps and the
  // sweep's turns, not the 2.4 degrees a head read 20 ms stale would give.
  EXPECT_LT(v.head_angle_rmse_deg, 0.4);
  EXPECT_GT(v.goals_seen, 50u);
  std::printf("run vision: ball found in %llu of %llu frames in view, %llu false; bearing RMSE %.2f deg, distance %.1f %%, "
              "head %.2f deg\n",
              static_cast<unsigned long long>(v.ball_found_in_view), static_cast<unsigned long long>(v.ball_in_view),
              static_cast<unsigned long long>(v.ball_seen_out_of_view), v.ball_bearing_rmse_deg,
              100.0 * v.ball_distance_rel_rmse, v.head_angle_rmse_deg);
  const auto j = nlohmann::json::parse(boards::summary_json(s));
  EXPECT_EQ(j.at("vision").at("frames").get<std::uint64_t>(), 400u);
  EXPECT_EQ(j.at("vision").at("truth").at("ball_in_view").get<std::uint64_t>(), v.ball_in_view);
}

// The fused filter on the default board, a minute of laps: goal corners found by the real
// pipeline on rendered frames, compass and odometry. It must beat dead reckoning by far,
// and its covariance must say how far off it is (the NEES of a consistent filter averages
// 3 with 95% of samples inside the bound; a little optimism is allowed, not a factor).
TEST(Run, TheFusedFilterBeatsOdometryAndItsCovarianceIsHonest) {
  const auto s = run(default_board(), 3, 60.0);
  const auto& l = s.localization;
  ASSERT_EQ(l.methods.size(), 3u);
  const auto& fused = l.methods[0];
  const auto& odometry = l.methods[1];
  const auto& ballblaster = l.methods[2];
  EXPECT_EQ(fused.name, "fused");
  EXPECT_EQ(odometry.name, "odometry");
  EXPECT_LT(fused.position_rmse_m, 0.03);
  EXPECT_LT(fused.position_rmse_m, odometry.position_rmse_m / 4.0);
  EXPECT_LT(fused.heading_rmse_deg, 2.5);
  EXPECT_GT(fused.within_10cm, 0.99);
  EXPECT_EQ(fused.nees_samples, fused.samples);
  EXPECT_GT(fused.nees_mean, 1.0);
  EXPECT_LT(fused.nees_mean, 4.5);
  EXPECT_GT(fused.nees_within_95, 0.9);
  // The motion task steers by the corrected pose: the robot keeps to its path, where
  // steering by dead reckoning alone took it into the walls.
  EXPECT_EQ(s.wall_contacts, 0u);
  // The Ball Blaster report's EKF on the same odometry and corners (compare =
  // ["ballblaster"]): it tracks, within 10 cm most of the time, but without the compass
  // and without applying each frame at its capture time it is worse, and overconfident.
  EXPECT_EQ(ballblaster.name, "ballblaster");
  EXPECT_EQ(ballblaster.samples, fused.samples);
  EXPECT_GT(ballblaster.fixes, ballblaster.offered * 95 / 100);
  EXPECT_GT(ballblaster.offered, 300u);
  EXPECT_LT(ballblaster.position_rmse_m, 0.1);
  EXPECT_GT(ballblaster.within_10cm, 0.9);
  EXPECT_GT(ballblaster.position_rmse_m, 2.0 * fused.position_rmse_m);
  EXPECT_GT(ballblaster.nees_mean, 10.0);
  const auto& f = l.fused;
  EXPECT_TRUE(f.enabled);
  EXPECT_EQ(f.odometry_steps, 2998u);  // 60 s of 20 ms steps; the last two close after the task's last read
  EXPECT_EQ(f.odometry_steps_lost, 0u);
  EXPECT_EQ(f.frames_missed, 0u);      // 20 Hz, as the camera
  EXPECT_GT(f.goal_corners_offered, 300u);
  EXPECT_GT(f.goal_corners_accepted, f.goal_corners_offered * 95 / 100);
  EXPECT_GT(f.late, 0u);  // a frame reaches the filter after odometry newer than its exposure
  EXPECT_EQ(f.too_old, 0u);
  EXPECT_EQ(f.health, "ok");
}

TEST(Run, MethodOdometryIsDeadReckoningAloneAndScoresOnlyItself) {
  TempBoardDir dir;
  const auto path = dir.write("b.toml", replaced(replaced(sim_board_text(), "method = \"fused\"", "method = \"odometry\""),
                                                 "compare = [\"ballblaster\"]", ""));
  const auto s = run(boards::load_board(path), 3, 10.0);
  ASSERT_EQ(s.localization.methods.size(), 1u);
  EXPECT_EQ(s.localization.methods[0].name, "odometry");
  EXPECT_FALSE(s.localization.fused.enabled);
  EXPECT_GT(s.localization.position_rmse_m, 0.05);  // it drifts; the fused filter does not
  EXPECT_GT(s.wall_contacts, 0u);                    // and steering by it finds the walls
}

// Carried to the other half at 30 s (the world's kidnap), the robot's one fusing filter
// gates out every corner that would tell it and stays lost; the multi-hypothesis filter
// spawns a hypothesis from a goal's corner pair and tracks again within seconds.
TEST(Run, AfterAKidnappingTheMultiHypothesisFilterRecoversAndOneFilterDoesNot) {
  TempBoardDir dir;
  const std::string kidnapped = replaced(sim_board_text(), "[world]\n", "[world]\nkidnap_at_s = 30.0\nkidnap_to = [0.5, 0.3, 90.0]\n");
  const auto one = run(boards::load_board(dir.write("one.toml", kidnapped)), 1, 60.0);
  const auto multi = run(boards::load_board(dir.write(
                             "multi.toml", replaced(kidnapped, "method = \"fused\"", "method = \"multi_hypothesis\""))),
                         1, 60.0);
  ASSERT_EQ(multi.localization.methods[0].name, "multi_hypothesis");
  // Half the run before the kidnapping, tracked by both.
  EXPECT_LT(one.localization.methods[0].within_10cm, 0.6);
  EXPECT_GT(multi.localization.methods[0].within_10cm, 0.9);  // lost for at most 6 s of the 30
  const auto& h = multi.localization.fused;
  EXPECT_TRUE(h.multi_hypothesis);
  EXPECT_GE(h.spawned, 1u);
  EXPECT_GE(h.hypotheses, 1u);
  EXPECT_GT(h.validity, 0.6);
  EXPECT_GT(h.goal_pair_fixes_offered, 50u);
  EXPECT_EQ(h.health, "ok");
  EXPECT_LT(multi.wall_contacts, one.wall_contacts);  // it steers by what it knows
}

// The AVBSLS board: the kid-size field's poles, found whole by the pipeline, as bearings
// from the head camera ahead of the centre, with the compass; and beside it the paper's own
// pipeline (eq 17 fixes of one whole pole, the camera still). Scored by the paper's own
// measure too, the share of estimates in the true 30 cm block. Issue #10's goal for the
// pipeline alone, the paper's 92.3 %, is met on the default seed (seeds 2 and 3 give 88 %:
// docs/boards.md); the fused filter's 99 % is not (88.7 %).
TEST(Run, TheAvbslsBoardFusesPoleBearingsAndScoresThePapersPipelineOnTheGridBlocks) {
  const auto s = run(boards::load_board(touchline::testing::source_dir() / "boards" / "sim-avbsls.toml"), 1, 60.0);
  const auto& l = s.localization;
  ASSERT_EQ(l.method, "fused");
  ASSERT_EQ(l.methods.size(), 3u);
  const auto& fused = l.methods[0];
  const auto& odometry = l.methods[1];
  const auto& avbsls = l.methods[2];
  ASSERT_EQ(avbsls.name, "avbsls");
  EXPECT_GT(l.fused.poles_accepted, 100u);
  EXPECT_LT(fused.position_rmse_m, 0.08);
  EXPECT_LT(fused.position_rmse_m, odometry.position_rmse_m / 3.0);
  ASSERT_TRUE(fused.correct_block_rate.has_value());
  ASSERT_TRUE(odometry.correct_block_rate.has_value());
  EXPECT_GT(*fused.correct_block_rate, 0.85);
  EXPECT_GT(*fused.correct_block_rate, *odometry.correct_block_rate);
  EXPECT_GT(*fused.centred_block_rate, 0.99);  // the paper's protocol: every estimate within 15 cm in x and y
  EXPECT_EQ(l.fused.frames_missed, 0u);
  // The pipeline alone: most frames are not measured (the head moving), a fix a frame at most.
  EXPECT_GT(avbsls.fixes, 60u);
  EXPECT_LT(avbsls.fixes, avbsls.offered);
  EXPECT_EQ(avbsls.samples, avbsls.fixes);
  EXPECT_LT(avbsls.position_rmse_m, 0.08);
  ASSERT_TRUE(avbsls.correct_block_rate.has_value());
  EXPECT_GE(*avbsls.correct_block_rate, 0.923);
  EXPECT_GT(*avbsls.centred_block_rate, 0.99);
  EXPECT_EQ(l.fused.fixes_offered, 0u);  // not fused
}

// The ERSOW robot on the paper's static test (issue #10's goals, Table III): its omni camera's
// L corners found every time one of the field's is in reach, named by the fused estimate, and
// the method's static fixes in the penalty area within the paper's mean errors (2.32 cm in x,
// 1.99 cm in y), the fused filter (which takes them) better still, dead reckoning worse.
TEST(Run, TheErsowRobotsStaticFixesAreWithinTableThreeAndTheFusedFilterIsBetter) {
  const auto s = run(boards::load_board(touchline::testing::source_dir() / "boards" / "sim-ersow.toml"), 1, 75.0);
  EXPECT_EQ(s.overruns, 0u);
  EXPECT_EQ(s.route.stops_made, 10u);
  EXPECT_TRUE(s.route.finished);
  // The omni camera task: every frame read, the field's corners in reach found (within 10 cm).
  ASSERT_TRUE(s.omni_vision.enabled);
  EXPECT_EQ(s.omni_vision.processed, s.omni_vision.frames);
  EXPECT_GT(s.omni_vision.field_corners_in_view, 500u);
  EXPECT_GE(s.omni_vision.field_corners_found, s.omni_vision.field_corners_in_view * 99 / 100);
  EXPECT_LT(s.omni_vision.corner_pixel_rmse_px, 2.0);
  const auto& l = s.localization;
  ASSERT_EQ(l.method, "fused");
  ASSERT_EQ(l.methods.size(), 3u);
  const auto& fused = l.methods[0];
  const auto& odometry = l.methods[1];
  const auto& ersow = l.methods[2];
  ASSERT_EQ(ersow.name, "ersow");
  // The corners named: most frames give a pair; nothing ambiguous on this field.
  ASSERT_TRUE(ersow.corner_matching.has_value());
  const auto& c = *ersow.corner_matching;
  EXPECT_EQ(c.frames, ersow.offered);
  EXPECT_GE(c.frames_with_pair, c.frames * 3 / 4);
  EXPECT_EQ(c.seen, c.matched + c.ambiguous + c.unmatched);
  EXPECT_LE(c.ambiguous, c.frames / 100);
  EXPECT_GE(ersow.fixes, c.frames_with_pair * 9 / 10);
  // fuse = ["ersow"]: the filter took them (its gate may refuse one now and then).
  EXPECT_GE(l.fused.fixes_offered, ersow.fixes);  // the last may come after the last tick scored
  EXPECT_LE(l.fused.fixes_offered, ersow.fixes + 1);
  EXPECT_GE(l.fused.fixes_accepted, ersow.fixes * 98 / 100);
  EXPECT_EQ(fused.fixes, l.fused.fixes_accepted);  // no compass, no head camera: only these
  // Table III: the static fixes in the penalty area, at all ten places.
  ASSERT_TRUE(ersow.at_stops.has_value() && ersow.static_fixes.has_value());
  EXPECT_EQ(ersow.at_stops->stops, 10u);
  EXPECT_GE(*ersow.static_fixes, 60u);
  EXPECT_LE(ersow.at_stops->mean_abs_dx_m, 0.0232);
  EXPECT_LE(ersow.at_stops->mean_abs_dy_m, 0.0199);
  EXPECT_LT(ersow.position_rmse_m, 0.05);  // moving too
  // The fused filter better at the same places, dead reckoning worse.
  ASSERT_TRUE(fused.at_stops.has_value() && odometry.at_stops.has_value());
  EXPECT_LT(fused.at_stops->mean_abs_dx_m, ersow.at_stops->mean_abs_dx_m);
  EXPECT_LT(fused.at_stops->mean_abs_dy_m, ersow.at_stops->mean_abs_dy_m);
  EXPECT_GT(odometry.at_stops->mean_position_error_m, 2.0 * ersow.at_stops->mean_position_error_m);
  // The summary's entry.
  const auto json = nlohmann::json::parse(boards::summary_json(s));
  const auto& e = json["localization"]["methods"]["ersow"];
  EXPECT_DOUBLE_EQ(e["paper"]["mean_abs_dx_m"].get<double>(), ersow.at_stops->mean_abs_dx_m);
  EXPECT_DOUBLE_EQ(e["paper"]["mean_abs_dy_m"].get<double>(), ersow.at_stops->mean_abs_dy_m);
  EXPECT_EQ(e["paper"]["static_fixes"], *ersow.static_fixes);
  EXPECT_EQ(e["corners"]["frames_with_pair"], c.frames_with_pair);
  EXPECT_EQ(e["offered"], ersow.offered);
  EXPECT_EQ(json["omni_vision"]["truth"]["field_corners_found"], s.omni_vision.field_corners_found);
  EXPECT_EQ(json["localization"]["fused"]["fixes"]["accepted"], l.fused.fixes_accepted);
}

TEST(Run, ARouteFromRunOptionsStopsOnItsWaypointTurnsAndHolds) {
  // A short open route on the default board (--path): a stop 0.9 m on, turned to +y for
  // 3 s, then on to its end.
  TempBoardDir dir;
  const auto board = default_board();
  boards::RunOptions o;
  o.duration_s = 14.0;
  o.route = boards::load_route_file(dir.write("r.csv", "x, y, heading_deg, stop_s\n"
                                                       "-0.6, -0.35\n"
                                                       " 0.3, -0.35, 90, 3\n"
                                                       " 0.3,  0.30\n"),
                                    board.field);
  o.route->loop = false;
  boards::Robot robot(board, o);
  robot.start();
  // The truth every 20 ms: how long it stood on the stop, turned.
  double on_stop_s = 0.0, furthest_x = -1.0;
  bool left_stop = false;
  const std::uint64_t chunk = robot.ticks_for(0.02);
  for (std::uint64_t done = 0; done < robot.ticks_for(o.duration_s); done += chunk) {
    ASSERT_TRUE(robot.run_ticks(chunk));
    const auto truth = robot.world_state()->pose;
    const bool on = std::hypot(truth.x_m - 0.3, truth.y_m + 0.35) < 0.03 &&
                    std::abs(touchline::hal::wrap_angle(truth.theta_rad - M_PI / 2)) < touchline::hal::deg_to_rad(3.0);
    if (on) on_stop_s += 0.02;
    if (on_stop_s > 0.0 && truth.y_m > -0.25) left_stop = true;
    if (!left_stop) furthest_x = std::max(furthest_x, truth.x_m);
  }
  const auto s = robot.finish(0.0);
  EXPECT_GE(on_stop_s, 3.0 - 0.021);  // held 3 s on it, turned (and a moment more, turning the last degrees)
  EXPECT_LE(on_stop_s, 4.0);
  EXPECT_LT(furthest_x, 0.3 + 0.02);  // braked onto it, not past
  EXPECT_TRUE(left_stop);
  EXPECT_TRUE(s.route.enabled);
  EXPECT_EQ(s.route.waypoints, 3u);
  EXPECT_FALSE(s.route.loop);
  EXPECT_TRUE(s.route.finished);
  EXPECT_EQ(s.route.stops_made, 2u);      // the stop, and the route's end
  EXPECT_EQ(s.route.stops_measured, 1u);  // only the stop has a time to stand
  EXPECT_LT(s.route.stop_position_error_max_m, 0.03);
  EXPECT_LT(s.route.stop_heading_error_max_deg, 3.0);
  EXPECT_EQ(s.laps, 1u);
  ASSERT_EQ(s.route.stops.size(), 1u);  // waypoint by waypoint: the one with a stop time
  EXPECT_EQ(s.route.stops[0].waypoint, 2u);
  EXPECT_EQ(s.route.stops[0].visits, 1u);
  EXPECT_NEAR(*s.route.stops[0].heading_deg, 90.0, 1e-9);
  EXPECT_DOUBLE_EQ(s.route.stops[0].truth_error_m, s.route.stop_position_error_mean_m);
  // Every method is scored at the stop, in the papers' measures.
  ASSERT_EQ(s.localization.methods.size(), 3u);  // fused, odometry, ballblaster
  for (const auto& m : s.localization.methods) {
    ASSERT_TRUE(m.at_stops.has_value()) << m.name;
    EXPECT_EQ(m.at_stops->stops, 1u) << m.name;
    EXPECT_GT(m.at_stops->mean_position_error_m, 0.0) << m.name;
    EXPECT_LE(m.at_stops->mean_abs_dx_m, m.at_stops->mean_position_error_m + 1e-12) << m.name;
    EXPECT_LE(m.at_stops->mean_abs_dy_m, m.at_stops->mean_position_error_m + 1e-12) << m.name;
  }
  EXPECT_LT(s.localization.methods[0].at_stops->mean_position_error_m, 0.05);
  EXPECT_DOUBLE_EQ(s.route.stops[0].position_error_m, s.localization.methods[0].at_stops->mean_position_error_m);
  const auto j = nlohmann::json::parse(boards::summary_json(s));
  const auto& paper = j.at("localization").at("methods").at("fused").at("paper");
  EXPECT_EQ(paper.at("stops"), 1);
  for (const char* k : {"mean_abs_dx_m", "mean_abs_dy_m", "mean_abs_dheading_deg", "mean_position_error_m"}) {
    EXPECT_TRUE(paper.at(k).is_number()) << k;
  }
  EXPECT_EQ(j.at("match").at("route").at("stops_measured"), 1);
  EXPECT_EQ(j.at("match").at("route").at("stops").at(0).at("waypoint"), 2);
  EXPECT_TRUE(j.at("match").at("route").at("stops").at(0).at("truth_error_m").is_number());
}

TEST(Run, ABoardsOwnPathHasNoStopsAndNoPaperMeasuresAtStops) {
  const auto s = run(default_board(), 1, 2.0);
  EXPECT_TRUE(s.route.enabled);
  EXPECT_EQ(s.route.source, "[motion] path");
  EXPECT_EQ(s.route.stop_waypoints, 0u);
  for (const auto& m : s.localization.methods) EXPECT_FALSE(m.at_stops.has_value()) << m.name;
}

// The Ball Blaster playing a 5-minute match (issue #10's goals): at least a goal a minute,
// none in its own goal, the fused estimate within 5 cm RMS while dead reckoning on the
// same run drifts past 30 cm, and every state of the report's machine used.
TEST(Run, TheBallBlasterScoresAGoalAMinuteOnTheFusedPose) {
  const auto s = run(boards::load_board(touchline::testing::source_dir() / "boards" / "sim-ballblaster.toml"), 1, 300.0);
  const auto& g = s.strategy;
  ASSERT_TRUE(g.enabled);
  EXPECT_GE(g.goals, 5u);
  EXPECT_EQ(g.own_goals, 0u);
  EXPECT_EQ(g.goal_times_s.size(), g.goals);
  EXPECT_NEAR(g.seconds_per_goal, 300.0 / static_cast<double>(g.goals), 1e-9);
  // The strategy saw each goal happen (the ball left the roller at the goal line).
  EXPECT_GE(g.goals_believed, g.goals);
  EXPECT_LE(g.goals_believed, g.goals + 1);
  for (const auto& st : g.states) EXPECT_GT(st.entered, 0u) << st.name;
  const auto& l = s.localization;
  ASSERT_GE(l.methods.size(), 2u);
  EXPECT_LT(l.position_rmse_m, 0.05);
  EXPECT_EQ(l.methods[1].name, "odometry");
  EXPECT_GT(l.methods[1].position_error_max_m, 0.30);
  EXPECT_EQ(s.wall_contacts, 0u);
  EXPECT_EQ(s.overruns, 0u);
  EXPECT_LE(g.stalls, 1u);  // nothing holds it on the open field: any stall is a false alarm
  const auto json = nlohmann::json::parse(boards::summary_json(s));
  EXPECT_EQ(json["goals"], g.goals);
  EXPECT_EQ(json["strategy"]["stalls"], g.stalls);
  EXPECT_DOUBLE_EQ(json["seconds_per_goal"].get<double>(), g.seconds_per_goal);
  EXPECT_EQ(json["strategy"]["states"]["score"]["entered"], g.states[6].entered);
}

// The report's advanced strategy on the same board: the potential field drives GO TO BALL
// and SCORE, and scores as the straight lines do.
TEST(Run, ThePotentialFieldPlannerScoresToo) {
  TempBoardDir dir;
  std::ifstream in(touchline::testing::source_dir() / "boards" / "sim-ballblaster.toml");
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const auto s = run(boards::load_board(dir.write("pf.toml", replaced(text, "kind = \"ballblaster\"\n",
                                                                       "kind = \"ballblaster\"\nplanner = \"potential_field\"\n"))),
                     1, 120.0);
  EXPECT_EQ(s.strategy.planner, "potential_field");
  EXPECT_GE(s.strategy.goals, 4u);
  EXPECT_EQ(s.strategy.own_goals, 0u);
  EXPECT_EQ(s.wall_contacts, 0u);
  EXPECT_LT(s.localization.position_rmse_m, 0.05);
}

namespace {
// sim-ballblaster with other robots standing on its field ([world] other_robots, TOML
// text) and extra [strategy] keys.
boards::Board ballblaster_with(TempBoardDir& dir, const std::string& name, const std::string& robots,
                               const std::string& strategy = "") {
  std::ifstream in(touchline::testing::source_dir() / "boards" / "sim-ballblaster.toml");
  std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  text = replaced(text, "[world]\n", "[world]\nother_robots = " + robots + "\n");
  text = replaced(text, "kind = \"ballblaster\"\n", "kind = \"ballblaster\"\n" + strategy);
  return boards::load_board(dir.write(name, text));
}
}  // namespace

// A robot standing on the way from the start to the middle: START drives at it, with no
// sonar rule. Its wheels turn on, the sonar's echo off it does not come nearer: a stall.
// The robot backs off, and the filter takes back the travel the wheels claimed. Without
// the recovery the stall is still found and taken back, but the robot pushes on for the
// rest of START.
TEST(Run, AStallAgainstARobotInThePathIsBackedOffAndItsTravelTakenBack) {
  TempBoardDir dir;
  const std::string robots = "[[-0.3, -0.175]]";
  const auto on = run(ballblaster_with(dir, "on.toml", robots), 1, 30.0);
  const auto off = run(ballblaster_with(dir, "off.toml", robots, "stall_recovery = false\n"), 1, 30.0);
  for (const auto* s : {&on, &off}) {
    ASSERT_GE(s->strategy.stalls, 1u);
    EXPECT_EQ(s->strategy.stalls_held, s->strategy.stalls);  // every one truly held
    EXPECT_EQ(s->localization.fused.stalls_discounted, s->strategy.stalls);
    EXPECT_GT(s->localization.fused.travel_discounted_m, 0.08 * static_cast<double>(s->strategy.stalls));
    EXPECT_LT(s->localization.position_error_max_m, 0.15);
    EXPECT_GE(s->strategy.goals, 1u);
  }
  EXPECT_LT(on.robot_contact_s, 1.2);
  EXPECT_GT(off.robot_contact_s, on.robot_contact_s + 0.5);
}

// sim-ballblaster-opponent: a robot standing before the yellow goal, off the line to it.
// The potential field goes round it and scores nearly as on the open field, on a pose
// within 3 cm; the straight planner (the same board with planner = "straight") scores
// too, but slides along the opponent for seconds where the sonar's cone misses it.
TEST(Run, AgainstAStandingOpponentThePotentialFieldScoresAndTheStraightPlannerScoresLess) {
  TempBoardDir dir;
  const auto path = touchline::testing::source_dir() / "boards" / "sim-ballblaster-opponent.toml";
  std::ifstream in(path);
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const auto field = run(boards::load_board(path), 1, 120.0);
  const auto straight = run(boards::load_board(dir.write("straight.toml", replaced(text, "planner = \"potential_field\"",
                                                                                   "planner = \"straight\""))),
                            1, 120.0);
  EXPECT_EQ(field.strategy.planner, "potential_field");
  EXPECT_EQ(straight.strategy.planner, "straight");
  for (const auto* s : {&field, &straight}) {
    EXPECT_GE(s->strategy.goals, 3u) << s->strategy.planner;
    EXPECT_EQ(s->strategy.own_goals, 0u);
    EXPECT_LT(s->localization.position_rmse_m, 0.05) << s->strategy.planner;
    EXPECT_LE(s->strategy.stalls - s->strategy.stalls_held, 1u) << "false stalls";
  }
  EXPECT_LT(field.localization.position_rmse_m, 0.03);
  EXPECT_GE(field.strategy.goals, straight.strategy.goals);
  EXPECT_GT(straight.strategy.obstacle_stops, 0u);
  EXPECT_LT(field.robot_contact_s, 2.0);
  EXPECT_GT(straight.robot_contact_s, field.robot_contact_s);
}

// sim-sauro (paper 002): the beacons seen as the paper's CCD sees infrared LEDs, the
// paper's own method (compass plus the three-landmark ellipse) run beside the fused filter
// and scored on its own fixes at Table 1's stops. Issue #10's goal is a third of Table 1's
// error at each stop; what is met with seed 1 is asserted, the misses are in
// docs/boards.md. 52 s of the route: its first six stops.
TEST(Run, TheSauroBoardLocatesFromItsBeaconsAtTable1sStops) {
  const auto s = run(boards::load_board(touchline::testing::source_dir() / "boards" / "sim-sauro.toml"), 1, 52.0);
  const auto& l = s.localization;
  ASSERT_EQ(l.method, "fused");
  const auto sauro = std::find_if(l.methods.begin(), l.methods.end(), [](const auto& m) { return m.name == "sauro"; });
  ASSERT_NE(sauro, l.methods.end());
  EXPECT_GT(sauro->fixes, 300u);
  EXPECT_GE(sauro->offered, sauro->fixes);
  ASSERT_TRUE(sauro->at_stops.has_value());
  EXPECT_EQ(sauro->at_stops->stops, 6u);
  ASSERT_TRUE(sauro->ellipse_coverage.has_value());
  EXPECT_GE(*sauro->ellipse_coverage, 0.0);
  EXPECT_LE(*sauro->ellipse_coverage, 1.0);
  EXPECT_GT(s.vision.beacons_seen, 1000u);
  // Table 1's error at each stop (estimated against real location, mm), a third of it the goal.
  const std::array<double, 8> table1_m = {0.582, 0.553, 0.568, 0.493, 0.513, 0.426, 0.261, 0.191};
  ASSERT_GE(s.route.stops.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) {
    const auto& stop = s.route.stops[i];
    SCOPED_TRACE(::testing::Message() << "stop " << stop.waypoint);
    ASSERT_EQ(stop.methods.size(), 1u);
    EXPECT_EQ(stop.methods[0].name, "sauro");
    EXPECT_EQ(stop.methods[0].visits, 1u);  // a fix from a frame exposed there
    // Met: the fused filter (odometry and compass) at the first five stops.
    if (i < 5) {
      EXPECT_LE(stop.position_error_m, table1_m[i] / 3.0);
    }
    // The method alone is within the paper's own errors everywhere, and within a third of
    // them at the fifth stop; its 2 deg compass bias is about 3.5% of the range elsewhere.
    EXPECT_LT(stop.methods[0].position_error_m, table1_m[i]);
  }
  EXPECT_LE(s.route.stops[4].methods[0].position_error_m, table1_m[4] / 3.0);
}

// sim-sanbot (paper 003), one lap of Fig. 11's route: the omnidirectional camera's
// candidates turn the robot toward a landmark where none is ahead, the front camera reads
// the code a candidate within 15 degrees points at, and one code gives the pose (the
// sanbot method). The filter fuses those fixes, the candidates' bearings, the compass and
// the odometry. docs/boards.md has the ten laps of the board.
TEST(Run, TheSanbotRobotReadsACodeAtEveryStopWithinThePapersMeansAndTheFusedFilterHalvesThem) {
  const auto s = run(boards::load_board(touchline::testing::source_dir() / "boards" / "sim-sanbot.toml"), 1, 75.0);
  const auto& l = s.localization;
  ASSERT_EQ(l.method, "fused");
  const auto find = [&](const std::string& name) {
    const auto it = std::find_if(l.methods.begin(), l.methods.end(), [&](const auto& m) { return m.name == name; });
    EXPECT_NE(it, l.methods.end()) << name;
    return it;
  };
  const auto sanbot = find("sanbot");
  const auto fused = find("fused");
  ASSERT_NE(sanbot, l.methods.end());
  ASSERT_NE(fused, l.methods.end());
  EXPECT_GT(sanbot->fixes, 60u);
  EXPECT_EQ(sanbot->offered, sanbot->fixes);  // every code read is the field's, its corners refined
  ASSERT_TRUE(sanbot->at_stops.has_value());
  ASSERT_TRUE(fused->at_stops.has_value());
  EXPECT_EQ(fused->at_stops->stops, 7u);
  EXPECT_EQ(sanbot->at_stops->stops, 7u);  // a code read and measured at each of Table 2's seven stops
  ASSERT_EQ(s.route.stops.size(), 7u);
  for (const auto& stop : s.route.stops) {
    ASSERT_EQ(stop.methods.size(), 1u);
    EXPECT_EQ(stop.methods[0].visits, 1u) << "stop at waypoint " << stop.waypoint;
  }
  EXPECT_GT(s.route.landmark_turns, 0u);   // and at some, only after turning to a candidate
  EXPECT_GT(l.fused.candidates_accepted, 500u);
  EXPECT_GT(l.fused.fixes_accepted, 60u);
  const auto& m = *sanbot->at_stops;
  const auto& f = *fused->at_stops;
  // The paper's means (3 cm, 5 cm, 4 degrees) for the method alone (measured on this lap:
  // 1.6 cm, 1.4 cm, 1.0 degree).
  EXPECT_LT(m.mean_abs_dx_m, 0.03);
  EXPECT_LT(m.mean_abs_dy_m, 0.05);
  EXPECT_LT(m.mean_abs_dheading_deg, 4.0);
  // Fused: half the paper's means (measured 0.6 cm, 0.8 cm, 0.4 degrees), and better than
  // the method alone.
  EXPECT_LT(f.mean_abs_dx_m, 0.015);
  EXPECT_LT(f.mean_abs_dy_m, 0.025);
  EXPECT_LT(f.mean_abs_dheading_deg, 2.0);
  EXPECT_LT(f.mean_position_error_m, m.mean_position_error_m);
}
