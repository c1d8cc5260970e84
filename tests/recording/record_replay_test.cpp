// Record and replay (issue #10, item 5): a recorded run replays to its trace hash; the
// log says what it holds; a log that is not one, or is damaged or changed, says so.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <chrono>
#include <thread>

#include "temp_board.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/robot.hpp"
#include "touchline/boards/vision_config.hpp"
#include "touchline/executive/stop_request.hpp"
#include "touchline/recording/log_file.hpp"
#include "touchline/recording/recorder.hpp"

using ::testing::HasSubstr;
using touchline::boards::load_board;
using touchline::boards::replay_robot;
using touchline::boards::run_robot;
using touchline::boards::RunOptions;
using touchline::boards::RunSummary;
using touchline::recording::LogError;
using touchline::recording::LogFile;
using touchline::testing::replaced;
using touchline::testing::sim_board_text;
using touchline::testing::source_dir;
using touchline::testing::TempBoardDir;

namespace {

RunSummary record(const std::string& board, const std::filesystem::path& log, double seconds = 3.0) {
  RunOptions o;
  o.duration_s = seconds;
  o.record_file = log.string();
  return run_robot(load_board(source_dir() / "boards" / board), o);
}

// Runs `sql` on a log, as a user's tool would.
void edit(const std::filesystem::path& log, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(log.c_str(), &db), SQLITE_OK);
  char* message = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &message);
  EXPECT_EQ(rc, SQLITE_OK) << (message ? message : "");
  sqlite3_free(message);
  sqlite3_close(db);
}

std::string log_error(const std::filesystem::path& file) {
  try {
    const LogFile log(file.string());
  } catch (const LogError& e) {
    return e.what();
  }
  return "no error";
}

const touchline::boards::TaskReport& task(const RunSummary& s, const std::string& name) {
  for (const auto& t : s.tasks) {
    if (t.name == name) return t;
  }
  throw std::runtime_error("no task " + name);
}

class Recorded : public ::testing::Test {
 protected:
  TempBoardDir dir_;
  std::filesystem::path log_ = dir_.path() / "run.tlog";
};

}  // namespace

TEST_F(Recorded, SimReplaysToTheRecordedTraceHash) {
  RunOptions plain;
  plain.duration_s = 3.0;
  const auto unrecorded = run_robot(load_board(source_dir() / "boards" / "sim.toml"), plain);
  const auto recorded = record("sim.toml", log_);
  // Recording changes nothing the robot does, nor what the monitor scores.
  EXPECT_EQ(recorded.trace_hash, unrecorded.trace_hash);
  EXPECT_EQ(recorded.localization.position_rmse_m, unrecorded.localization.position_rmse_m);
  EXPECT_EQ(recorded.vision.ball_in_view, unrecorded.vision.ball_in_view);
  EXPECT_TRUE(recorded.recording.enabled);
  EXPECT_EQ(recorded.recording.dropped, 0U);
  EXPECT_EQ(recorded.recording.frames, recorded.vision.frames);

  const auto replayed = replay_robot(log_.string());
  EXPECT_EQ(replayed.trace_hash, recorded.trace_hash);
  EXPECT_TRUE(replayed.replay.trace_hash_matches);
  EXPECT_EQ(replayed.replay.recorded_trace_hash, recorded.trace_hash);
  EXPECT_EQ(replayed.replay.divergence, "");
  EXPECT_EQ(replayed.ticks, recorded.ticks);
  EXPECT_EQ(replayed.board, recorded.board);
  // The software saw the same frames and found the same things in them.
  EXPECT_EQ(replayed.vision.processed, recorded.vision.processed);
  EXPECT_EQ(replayed.vision.ball_seen, recorded.vision.ball_seen);
  EXPECT_EQ(replayed.localization.fused.goal_corners_accepted, recorded.localization.fused.goal_corners_accepted);
  // No world: nothing to score the estimate against.
  EXPECT_TRUE(replayed.localization.methods.empty());
  EXPECT_FALSE(replayed.vision.scored);
  EXPECT_EQ(replayed.distance_driven_m, 0.0);
}

// The AVBSLS robot's head is the real Dynamixel driver on the bus emulator.
// SIGTERM ends a recorded run early and safely: the replay makes the same stop request at
// the same tick, and the safe stop's calls to the devices come as recorded.
TEST_F(Recorded, ARunStoppedOnRequestReplaysWithItsSafeStop) {
  touchline::executive::StopRequest request;
  RunOptions o;
  o.duration_s = 3.0;
  o.record_file = log_.string();
  o.stop_request = &request;
  const auto board = load_board(source_dir() / "boards" / "sim.toml");
  touchline::boards::Robot robot(board, o);
  robot.start();
  ASSERT_TRUE(robot.run_ticks(200));
  request.request(15);
  EXPECT_FALSE(robot.run_ticks(100));
  const auto recorded = robot.finish(0.0);
  ASSERT_TRUE(recorded.stopped_on_request);
  EXPECT_EQ(recorded.ticks, 200u);
  EXPECT_EQ(recorded.stopped_at_tick, 200u);
  {
    const LogFile log(log_.string());
    EXPECT_EQ(log.meta("stopped_on_request"), "1");
    EXPECT_EQ(log.meta("stop_signal"), "15");
    EXPECT_EQ(log.meta("ticks"), "200");
  }
  const auto replayed = replay_robot(log_.string());
  EXPECT_EQ(replayed.replay.divergence, "");
  EXPECT_TRUE(replayed.replay.trace_hash_matches);
  EXPECT_TRUE(replayed.stopped_on_request);
  EXPECT_EQ(replayed.stop_signal, 15);
  EXPECT_EQ(replayed.stopped_at_tick, 200u);
  EXPECT_EQ(replayed.ticks, 200u);
}

TEST_F(Recorded, AvbslsReplaysToTheRecordedTraceHash) {
  const auto recorded = record("sim-avbsls.toml", log_);
  const auto replayed = replay_robot(log_.string());
  EXPECT_EQ(replayed.trace_hash, recorded.trace_hash);
  EXPECT_TRUE(replayed.replay.trace_hash_matches);
  EXPECT_EQ(replayed.replay.divergence, "");
}

// The ERSOW robot: an omni base (three wheels) and a compass with drift.
TEST_F(Recorded, ErsowReplaysToTheRecordedTraceHash) {
  const auto recorded = record("sim-ersow.toml", log_, 2.0);
  const auto replayed = replay_robot(log_.string());
  EXPECT_EQ(replayed.trace_hash, recorded.trace_hash);
  EXPECT_EQ(replayed.replay.divergence, "");
  EXPECT_GT(recorded.recording.frames, 0U);
}

TEST_F(Recorded, SanbotSauroAndTheBallBlasterPlayingReplayToTheirTraceHashes) {
  // The Ball Blaster's 8 s: it finds the ball, drives to it and takes it (the strategy
  // task's head requests and wheel speeds, checked against the log's).
  for (const auto& [board, seconds] : {std::pair{"sim-sanbot.toml", 2.0}, std::pair{"sim-sauro.toml", 2.0},
                                       std::pair{"sim-ballblaster.toml", 8.0},
                                       std::pair{"sim-ballblaster-opponent.toml", 8.0}}) {
    const auto recorded = record(board, log_, seconds);
    const auto replayed = replay_robot(log_.string());
    EXPECT_EQ(replayed.trace_hash, recorded.trace_hash) << board;
    EXPECT_EQ(replayed.replay.divergence, "") << board;
  }
}

// The log holds the files the board names beside it (here a trained colour table): the
// replay needs neither the board nor them.
TEST_F(Recorded, TheLogIsSelfContained) {
  TempBoardDir boards_dir;
  const std::string boxes = "orange_hsi = [10.0, 35.0, 0.6, 1.0]\nyellow_hsi = [40.0, 70.0, 0.5, 1.0]\n"
                            "green_hsi = [100.0, 160.0, 0.4, 1.0]\nblue_hsi = [200.0, 250.0, 0.5, 1.0]\n"
                            "white_hsi = [0.0, 360.0, 0.0, 0.12, 0.8, 1.0]\n";
  touchline::boards::vision_table(load_board(boards_dir.write("boxes.toml", sim_board_text())))
      .save(boards_dir.path() / "field.lut");
  const auto board = boards_dir.write("table.toml", replaced(sim_board_text(), boxes, "table = \"field.lut\"\n"));
  RunOptions o;
  o.duration_s = 1.0;
  o.record_file = log_.string();
  const auto recorded = run_robot(load_board(board), o);
  {
    const LogFile log(log_.string());
    ASSERT_EQ(log.files().size(), 3U);
    EXPECT_EQ(log.files()[2].path, "field.lut");
    EXPECT_EQ(log.files()[2].what, "beside");
  }
  std::filesystem::remove_all(boards_dir.path());
  const auto replayed = replay_robot(log_.string());
  EXPECT_EQ(replayed.trace_hash, recorded.trace_hash);
  EXPECT_EQ(replayed.replay.divergence, "");
  EXPECT_EQ(replayed.board, board.string());
}

// A route given on the command line (--path) is in the log: the replay drives it too.
TEST_F(Recorded, ARouteFromThePathOptionReplays) {
  RunOptions o;
  o.duration_s = 3.0;
  o.record_file = log_.string();
  touchline::control::Route route;
  route.waypoints = {{-0.6, -0.35, std::nullopt, 0.0}, {0.1, -0.35, 1.5707963267948966, 0.5}, {0.1, 0.3, std::nullopt, 0.0}};
  route.loop = false;
  route.source = "route.csv";
  o.route = route;
  const auto board = load_board(source_dir() / "boards" / "sim.toml");
  const auto recorded = run_robot(board, o);
  RunOptions plain;
  plain.duration_s = 3.0;
  ASSERT_NE(run_robot(board, plain).trace_hash, recorded.trace_hash) << "the route should change the run";
  const auto replayed = replay_robot(log_.string());
  EXPECT_EQ(replayed.trace_hash, recorded.trace_hash);
  EXPECT_EQ(replayed.replay.divergence, "");
  EXPECT_EQ(replayed.route.source, "route.csv");
  EXPECT_EQ(replayed.route.waypoints, 3U);
}

TEST_F(Recorded, TheLogSaysWhatItHolds) {
  const auto s = record("sim.toml", log_);
  const LogFile log(log_.string());
  EXPECT_TRUE(log.complete());
  EXPECT_EQ(log.meta("board_name"), "sim");
  EXPECT_EQ(log.meta("seed"), "1");
  EXPECT_EQ(log.meta("trace_hash"), s.trace_hash);
  EXPECT_EQ(log.meta("ticks"), std::to_string(s.ticks));
  ASSERT_GE(log.files().size(), 2U);
  EXPECT_EQ(log.files()[0].path, "sim.toml");
  EXPECT_EQ(log.files()[1].path, "fields/ballblaster.toml");
  std::ifstream board(source_dir() / "boards" / "sim.toml");
  EXPECT_EQ(log.files()[0].content, std::string(std::istreambuf_iterator<char>(board), {}));

  // A record per call: the drive's are configure, start, stop, and one per release of
  // the odometry (read_encoders), wheels (run_loops) and motion (set_wheel_speeds) tasks,
  // but motion's first, which has no pose yet to steer by.
  const auto* drive = log.device("drive");
  ASSERT_NE(drive, nullptr);
  EXPECT_EQ(drive->kind, "wheel_drive");
  EXPECT_EQ(drive->backend, "sim");
  EXPECT_EQ(drive->records,
            3 + task(s, "odometry").releases + task(s, "wheels").releases + task(s, "motion").releases - 1);
  EXPECT_EQ(drive->first_ns, 0);
  EXPECT_EQ(drive->last_ns, static_cast<std::int64_t>(s.ticks - 1) * 5'000'000);
  const auto* camera = log.device("head_camera");
  ASSERT_NE(camera, nullptr);
  EXPECT_EQ(camera->frames, s.vision.frames);
  EXPECT_EQ(camera->records, 3 + task(s, "camera").releases);
  // 320 x 240 YUYV frames, deflated.
  EXPECT_GT(camera->raw_bytes, camera->frames * 320 * 240 * 2);
  EXPECT_LT(camera->stored_bytes, camera->raw_bytes);
  EXPECT_EQ(log.device("compass")->records, 3 + task(s, "compass").releases);

  const auto text = describe_log(log);
  for (const char* role : {"drive", "head_camera", "compass", "pan_tilt", "sonar", "ball_sensors", "roller"}) {
    EXPECT_THAT(text, HasSubstr(role));
  }
  EXPECT_THAT(text, HasSubstr(std::to_string(drive->records)));
  EXPECT_THAT(text, HasSubstr(std::to_string(camera->frames) + " frames"));
  EXPECT_THAT(text, HasSubstr("compression"));
  EXPECT_THAT(text, HasSubstr(s.trace_hash));
}

TEST_F(Recorded, AChangedEncoderValueChangesTheReplay) {
  const auto recorded = record("sim.toml", log_);
  // The drive's 100th encoder reading, its left wheel 40 counts further.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(log_.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* read = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db,
                               "SELECT r.seq, r.result FROM records r JOIN devices d ON d.id = r.device "
                               "WHERE d.role = 'drive' AND r.call = 4 ORDER BY r.seq LIMIT 1 OFFSET 100",
                               -1, &read, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(read), SQLITE_ROW);
  const auto seq = sqlite3_column_int64(read, 0);
  std::vector<unsigned char> result(static_cast<const unsigned char*>(sqlite3_column_blob(read, 1)),
                                    static_cast<const unsigned char*>(sqlite3_column_blob(read, 1)) +
                                        sqlite3_column_bytes(read, 1));
  sqlite3_finalize(read);
  ASSERT_EQ(result.size(), 40U);  // four counts and the stamp
  std::int64_t left = 0;
  std::memcpy(&left, result.data(), sizeof left);
  left += 40;
  std::memcpy(result.data(), &left, sizeof left);
  sqlite3_stmt* write = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db,
                               "UPDATE records SET result = ? WHERE seq = ? AND device = "
                               "(SELECT id FROM devices WHERE role = 'drive')",
                               -1, &write, nullptr),
            SQLITE_OK);
  sqlite3_bind_blob(write, 1, result.data(), static_cast<int>(result.size()), SQLITE_TRANSIENT);
  sqlite3_bind_int64(write, 2, seq);
  ASSERT_EQ(sqlite3_step(write), SQLITE_DONE);
  sqlite3_finalize(write);
  sqlite3_close(db);

  const auto replayed = replay_robot(log_.string());
  EXPECT_NE(replayed.trace_hash, recorded.trace_hash);
  EXPECT_FALSE(replayed.replay.trace_hash_matches);
  // The odometry moved, so the motion task steered otherwise than it did when recorded.
  EXPECT_THAT(replayed.replay.divergence, HasSubstr("drive: record"));
  EXPECT_THAT(replayed.replay.divergence, HasSubstr("set_wheel_speeds("));
}

TEST_F(Recorded, AMissingRecordIsADivergence) {
  record("sim.toml", log_);
  edit(log_, "DELETE FROM records WHERE seq = 20 AND device = (SELECT id FROM devices WHERE role = 'compass')");
  const auto replayed = replay_robot(log_.string());
  EXPECT_THAT(replayed.replay.divergence, HasSubstr("compass: record"));
  EXPECT_THAT(replayed.replay.divergence, HasSubstr("record 20 is missing"));
  EXPECT_FALSE(replayed.replay.trace_hash_matches);
}

TEST_F(Recorded, ACallAtAnotherTimeIsADivergence) {
  record("sim.toml", log_);
  edit(log_, "UPDATE records SET t_ns = t_ns + 1000 WHERE seq = 30 AND device = "
             "(SELECT id FROM devices WHERE role = 'sonar')");
  const auto replayed = replay_robot(log_.string());
  EXPECT_THAT(replayed.replay.divergence, HasSubstr("sonar: record 30: the software called range_read() at "));
  EXPECT_THAT(replayed.replay.divergence, HasSubstr("the log has it at "));
}

TEST_F(Recorded, ARecordedErrorIsReplayed) {
  record("sim.toml", log_);
  edit(log_, "UPDATE records SET error_code = 'timeout', error_message = 'compass: no sentence in 50 ms', "
             "result = x'' WHERE seq = 10 AND device = (SELECT id FROM devices WHERE role = 'compass')");
  const auto replayed = replay_robot(log_.string());
  EXPECT_EQ(replayed.replay.divergence, "");
  for (const auto& d : replayed.devices) {
    if (d.role != "compass") continue;
    EXPECT_EQ(d.errors, 1U);
    EXPECT_EQ(d.timeouts, 1U);
    EXPECT_EQ(d.last_error, "compass: no sentence in 50 ms");
  }
}

// A run killed while recording: its log is whole up to its last committed second, and
// replays to the trace hash of a run of that length.
TEST_F(Recorded, ALogCutShortReplaysAsFarAsItGoes) {
  record("sim.toml", log_);
  edit(log_, "DELETE FROM records WHERE t_ns >= 2000000000; UPDATE meta SET value = '0' WHERE key = 'complete';"
             "UPDATE meta SET value = '2000000000' WHERE key = 'recorded_through_ns'");
  RunOptions two;
  two.duration_s = 2.0;
  const auto run2 = run_robot(load_board(source_dir() / "boards" / "sim.toml"), two);
  const LogFile log(log_.string());
  EXPECT_FALSE(log.complete());
  EXPECT_THAT(describe_log(log), HasSubstr("incomplete"));
  const auto replayed = replay_robot(log_.string());
  EXPECT_FALSE(replayed.replay.log_complete);
  EXPECT_EQ(replayed.replay.divergence, "");
  EXPECT_EQ(replayed.ticks, 400U);
  EXPECT_EQ(replayed.trace_hash, run2.trace_hash);
}

// The same with a real SIGKILL: `touchline run --record` killed once its log holds two
// seconds; the log (with its -wal) replays, up to its last committed second, to the
// hash of an unrecorded run of that length.
TEST_F(Recorded, ALogOfAKilledRunReplays) {
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    dup2(null, STDOUT_FILENO);
    dup2(null, STDERR_FILENO);
    const std::string board = (source_dir() / "boards" / "sim.toml").string();
    execl(TOUCHLINE_BINARY, TOUCHLINE_BINARY, "run", "--board", board.c_str(), "--duration", "600", "--quiet",
          "--record", log_.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  std::int64_t through = 0;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (through < 2'000'000'000 && std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    try {
      through = LogFile(log_.string()).recorded_through_ns();
    } catch (const LogError&) {
      // not there yet
    }
  }
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  ASSERT_GE(through, 2'000'000'000);

  const LogFile log(log_.string());
  EXPECT_FALSE(log.complete());
  // `touchline log info` reads it, and says it is incomplete.
  EXPECT_THAT(describe_log(log), HasSubstr("incomplete"));
  EXPECT_GE(log.recorded_through_ns(), 2'000'000'000);
  const auto replayed = replay_robot(log_.string());
  EXPECT_FALSE(replayed.replay.log_complete);
  EXPECT_EQ(replayed.replay.divergence, "");
  EXPECT_EQ(replayed.ticks, static_cast<std::uint64_t>(log.recorded_through_ns() / 5'000'000));
  RunOptions same;
  same.duration_s = static_cast<double>(replayed.ticks) * 0.005;
  EXPECT_EQ(replayed.trace_hash, run_robot(load_board(source_dir() / "boards" / "sim.toml"), same).trace_hash);
}

// A damaged record's raw_size (the size its zlib result inflates to) is refused before
// anything is allocated for it; it was taken as is (a petabyte's resize, found by
// fuzz/log_fuzz.cpp).
TEST_F(Recorded, AnImpossibleRawSizeIsADamagedLogNotAnAllocation) {
  record("sim.toml", log_, 0.2);
  edit(log_, "UPDATE records SET raw_size = 1000000000000000 WHERE encoding != 'raw'");
  const LogFile log(log_.string());
  const auto* camera = log.device("head_camera");
  ASSERT_NE(camera, nullptr);
  touchline::recording::RecordCursor cursor(log_.string(), camera->id);
  touchline::recording::LogRecord r;
  try {
    while (cursor.next(r)) {
    }
    ADD_FAILURE() << "no error";
  } catch (const LogError& e) {
    EXPECT_THAT(e.what(), HasSubstr(": expected a raw_size from 0 to 67108864 bytes, found 1000000000000000"));
  }
}

// A meta value that should be a number and is not is the log's error, naming the key; it
// was std::stod's bare "stod" (found by fuzz/log_fuzz.cpp).
TEST_F(Recorded, AMetaValueThatIsNotANumberIsTheLogsError) {
  record("sim.toml", log_, 0.2);
  edit(log_, "UPDATE meta SET value = '1.5x' WHERE key = 'played_s'; UPDATE meta SET value = '-3' WHERE key = 'seed'");
  const LogFile log(log_.string());
  try {
    (void)describe_log(log);
    ADD_FAILURE() << "no error";
  } catch (const LogError& e) {
    EXPECT_THAT(e.what(), HasSubstr(": meta 'played_s': expected a finite number, found '1.5x'"));
  }
  EXPECT_THROW(
      {
        try {
          (void)replay_robot(log_.string());
        } catch (const LogError& e) {
          EXPECT_THAT(e.what(), HasSubstr(": meta 'seed': expected an unsigned integer, found '-3'"));
          throw;
        }
      },
      LogError);
}

TEST_F(Recorded, AFileThatIsNotALogSaysWhatItIs) {
  const auto board = source_dir() / "boards" / "sim.toml";
  EXPECT_THAT(log_error(board), HasSubstr("sim.toml: not a touchline log: expected an SQLite 3 database"));
  EXPECT_THAT(log_error(board), HasSubstr("found a file starting \"# The default si\""));
  EXPECT_THAT(log_error(dir_.path() / "absent.tlog"), HasSubstr("absent.tlog: no such log file"));
  std::ofstream(dir_.path() / "empty.tlog");
  EXPECT_THAT(log_error(dir_.path() / "empty.tlog"), HasSubstr("found an empty file"));

  const auto other = dir_.path() / "other.db";
  edit(other, "CREATE TABLE x (a)");
  EXPECT_THAT(log_error(other), HasSubstr("other.db: not a touchline log: expected an SQLite database with "
                                          "application_id 0x544c4f47 (\"TLOG\"), found one with application_id 0x00000000"));
  EXPECT_THROW(replay_robot(other.string()), LogError);
}

TEST_F(Recorded, ANewerSchemaOrADamagedLogIsRefused) {
  record("sim.toml", log_, 1.0);
  const auto newer = dir_.path() / "newer.tlog";
  std::filesystem::copy_file(log_, newer);
  edit(newer, "PRAGMA user_version = 7");
  EXPECT_THAT(log_error(newer), HasSubstr("newer.tlog: a touchline log of schema version 7, newer than this "
                                          "touchline reads (version 1)"));

  // Cut to half its length, as a copy that did not finish.
  const auto cut = dir_.path() / "cut.tlog";
  const auto size = std::filesystem::file_size(log_);
  std::filesystem::copy_file(log_, cut);
  std::filesystem::resize_file(cut, size / 2);
  const auto message = log_error(cut);
  EXPECT_THAT(message, HasSubstr("cut.tlog: cut short: its header says"));
  EXPECT_THAT(message, HasSubstr("the file has " + std::to_string(size / 2) + " bytes"));

  const auto foreign_meta = dir_.path() / "meta.tlog";
  std::filesystem::copy_file(log_, foreign_meta);
  edit(foreign_meta, "UPDATE meta SET value = 'other' WHERE key = 'format'");
  EXPECT_THAT(log_error(foreign_meta), HasSubstr("expected meta format = 'touchline-log', found 'other'"));
}

// The queue in virtual time: the producer waits for the writer, nothing is lost.
TEST(Recorder, InVirtualTimeAFullQueueWaitsAndLosesNothing) {
  TempBoardDir dir;
  const auto path = (dir.path() / "q.tlog").string();
  touchline::recording::LogHeader h;
  h.base_period_us = 5000;
  {
    touchline::recording::Recorder r(path, h, true, 4096);
    const int id = r.add_device("compass", "compass", "sim", "sim");
    r.begin({});
    std::array<std::byte, 1000> payload{};
    for (int i = 0; i < 500; ++i) {
      payload[0] = static_cast<std::byte>(i);
      r.record(id, touchline::recording::Call::compass_read, touchline::hal::Timestamp::from_ns(std::int64_t{i} * 5'000'000), {},
               nullptr, payload);
    }
    r.finish({500, 2.5, "0", 0.0});
    EXPECT_EQ(r.stats().records, 500U);
    EXPECT_EQ(r.stats().dropped, 0U);
    EXPECT_GT(r.stats().waits, 0U);
    EXPECT_EQ(r.stats().commits, 3U);  // on reaching 1 s and 2 s, and the rest
  }
  const LogFile log(path);
  EXPECT_EQ(log.device("compass")->records, 500U);
  EXPECT_EQ(log.device("compass")->last_ns, std::int64_t{499} * 5'000'000);
  touchline::recording::RecordCursor cursor(path, 1);
  touchline::recording::LogRecord rec;
  for (int i = 0; i < 500; ++i) {
    ASSERT_TRUE(cursor.next(rec));
    EXPECT_EQ(rec.seq, i);
    ASSERT_EQ(rec.result.size(), 1000U);
    EXPECT_EQ(rec.result[0], static_cast<std::byte>(i));
  }
  EXPECT_FALSE(cursor.next(rec));
}

// On the real clock a full queue drops the record and counts it; its number is left out.
TEST(Recorder, OnTheRealClockAFullQueueDropsAndCounts) {
  TempBoardDir dir;
  const auto path = (dir.path() / "q.tlog").string();
  touchline::recording::LogHeader h;
  h.base_period_us = 5000;
  touchline::recording::Recorder r(path, h, false, 4096);
  const int id = r.add_device("compass", "compass", "sim", "sim");
  // Queued before the writer starts, so that what fits is known: 100 + 3000 bytes do,
  // another 3000 do not, another 100 still do.
  std::array<std::byte, 100> small{};
  std::array<std::byte, 3000> big{};
  using touchline::hal::Timestamp;
  const auto compass_read = touchline::recording::Call::compass_read;
  r.record(id, compass_read, Timestamp::from_ns(0), {}, nullptr, small);
  r.record(id, compass_read, Timestamp::from_ns(1), {}, nullptr, big);
  r.record(id, compass_read, Timestamp::from_ns(2), {}, nullptr, big);
  r.record(id, compass_read, Timestamp::from_ns(3), {}, nullptr, small);
  EXPECT_EQ(r.stats().dropped, 1U);
  r.begin({});
  r.finish({1, 0.005, "0", 0.0});
  EXPECT_EQ(r.stats().records, 3U);
  const LogFile log(path);
  EXPECT_EQ(log.meta("dropped_records"), "1");
  touchline::recording::RecordCursor cursor(path, id);
  touchline::recording::LogRecord rec;
  std::vector<std::int64_t> seqs;
  while (cursor.next(rec)) seqs.push_back(rec.seq);
  EXPECT_EQ(seqs, (std::vector<std::int64_t>{0, 1, 3}));
}
