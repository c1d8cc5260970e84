// Board validation: each kind of error, with its file, line, message and hint.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <string>

#include "temp_board.hpp"
#include "touchline/boards/ball_sensors.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/registry.hpp"
#include "touchline/boards/robot.hpp"
#include "touchline/boards/vision_config.hpp"
#include "touchline/hal/device.hpp"
#include "touchline/hal/geometry.hpp"

namespace boards = touchline::boards;
using touchline::testing::line_of;
using touchline::testing::replaced;
using touchline::testing::sim_board_text;
using touchline::testing::TempBoardDir;
using ::testing::HasSubstr;

namespace {

// Loads `text` as a board and returns its diagnostics (none if it loaded).
std::vector<boards::Diagnostic> diagnose(const std::string& text, const boards::LoadOptions& options = {}) {
  TempBoardDir dir;
  const auto path = dir.write("board.toml", text);
  try {
    (void)boards::load_board(path, options);
  } catch (const boards::BoardError& e) {
    return e.diagnostics();
  }
  return {};
}

// The one diagnostic of a board with exactly one error.
boards::Diagnostic single(const std::string& text, const boards::LoadOptions& options = {}) {
  auto d = diagnose(text, options);
  EXPECT_EQ(d.size(), 1u) << (d.empty() ? "no error" : d[0].format() + (d.size() > 1 ? "\n" + d[1].format() : ""));
  return d.empty() ? boards::Diagnostic{} : d[0];
}

}  // namespace

TEST(Board, TheDefaultBoardLoads) {
  const auto board = boards::load_board(touchline::testing::source_dir() / "boards" / "sim.toml");
  EXPECT_EQ(board.name, "sim");
  EXPECT_EQ(board.field.name, "ballblaster");
  EXPECT_DOUBLE_EQ(board.field.length_m, 1.83);
  EXPECT_EQ(board.base_period_us, 5000);
  ASSERT_NE(board.task("localization"), nullptr);
  EXPECT_EQ(board.task("localization")->divisor, 10u);
  EXPECT_EQ(board.task("localization")->offset, 3u);
  EXPECT_TRUE(board.all_simulated());
  const auto* drive = board.device("drive");
  ASSERT_NE(drive, nullptr);
  EXPECT_EQ(drive->backend, "sim");
  EXPECT_DOUBLE_EQ(drive->role_params.number("wheel_radius_m"), 0.025);
  EXPECT_EQ(drive->role_params.integer("wheel_count"), 2);  // a default
  EXPECT_TRUE(drive->role_params.entries().at("wheel_count").defaulted);
}

TEST(Board, AnUnknownKeyNamesItsLineAndTheNearestKey) {
  const std::string text = replaced(sim_board_text(), "wheel_radius_m = 0.025", "wheel_radus_m = 0.025");
  auto diags = diagnose(text);
  // One error: the required key it was meant to be is not reported missing as well.
  ASSERT_EQ(diags.size(), 1u);
  EXPECT_EQ(diags[0].position.line, line_of(text, "wheel_radus_m"));
  EXPECT_EQ(diags[0].position.column, 1);
  EXPECT_EQ(diags[0].message, "unknown key 'wheel_radus_m' in [devices.drive]");
  EXPECT_EQ(diags[0].hint, "did you mean 'wheel_radius_m'?");
  EXPECT_THAT(diags[0].format(), HasSubstr("board.toml:" + std::to_string(diags[0].position.line) + ":1: error:"));
}

TEST(Board, AWrongTypeSaysWhatWasExpectedAndFound) {
  const std::string text = replaced(sim_board_text(), "counts_per_rev = 512", "counts_per_rev = \"512\"");
  const auto d = single(text);
  EXPECT_EQ(d.message, "'counts_per_rev' in [devices.drive] must be a number, found a string");
  EXPECT_EQ(d.position.line, line_of(text, "counts_per_rev"));
  EXPECT_EQ(d.position.column, 18);
}

TEST(Board, AFloatWhereAnIntegerIsNeededIsAnError) {
  const auto d = single(replaced(sim_board_text(), "base_period_us = 5000", "base_period_us = 5000.0"));
  EXPECT_EQ(d.message, "'base_period_us' in [executive] must be an integer, found a floating-point number");
}

TEST(Board, AValueOutOfRangeGivesTheRange) {
  const auto d = single(replaced(sim_board_text(), "wheel_base_m = 0.15", "wheel_base_m = 15.0"));
  EXPECT_EQ(d.message, "'wheel_base_m' in [devices.drive] must be between 0 and 2, found 15");
  EXPECT_EQ(d.hint, "differential: distance between the two wheels, metres");
}

TEST(Board, AMissingRequiredDeviceIsNamed) {
  std::string text = sim_board_text();
  const auto from = text.find("[devices.drive]");
  const auto to = text.find("[devices.compass]");
  text.erase(from, to - from);
  const auto d = diagnose(text);
  ASSERT_FALSE(d.empty());
  EXPECT_EQ(d[0].message, "the board has no [devices.drive], which every robot needs");
  // The tasks that need it say so as well, at their own lines.
  bool odometry_said = false;
  for (const auto& x : d) {
    if (x.message == "task 'odometry' needs the device 'drive', which the board lacks") {
      odometry_said = true;
      EXPECT_EQ(x.position.line, line_of(text, "odometry     ="));
    }
  }
  EXPECT_TRUE(odometry_said);
}

TEST(Board, AMissingRequiredParameterIsNamed) {
  const auto d = single(replaced(sim_board_text(), "max_wheel_speed_rad_s = 30.0\n", ""));
  EXPECT_EQ(d.message, "[devices.drive] is missing 'max_wheel_speed_rad_s' (a number)");
  EXPECT_EQ(d.hint, "the fastest wheel speed allowed, rad/s");
}

TEST(Board, AnUnknownBackendListsTheAvailableOnes) {
  const std::string text = replaced(sim_board_text(), "[devices.compass]\nbackend = \"sim\"",
                                    "[devices.compass]\nbackend = \"hidapi\"");
  auto d = diagnose(text);
  ASSERT_FALSE(d.empty());
  EXPECT_EQ(d[0].message, "unknown backend 'hidapi' for [devices.compass] (a compass)");
  EXPECT_EQ(d[0].hint, "available: sim, nmea, hid");
  EXPECT_EQ(d[0].position.line, line_of(text, "\"hidapi\""));
  EXPECT_EQ(d.size(), 1u);  // its other keys are not called unknown
}

TEST(Board, AMisspelledBackendGetsASuggestion) {
  const auto d = single(replaced(sim_board_text(), "[devices.sonar]\nbackend = \"sim\"", "[devices.sonar]\nbackend = \"sin\""));
  EXPECT_EQ(d.hint, "did you mean 'sim'?");
}

TEST(Board, AnUnknownRoleGetsASuggestion) {
  const auto d = single(replaced(sim_board_text(), "[devices.sonar]", "[devices.sonor]"));
  EXPECT_EQ(d.message, "unknown device role 'sonor' in [devices]");
  EXPECT_EQ(d.hint, "did you mean 'sonar'?");
}

TEST(Board, AStringOutsideItsChoices) {
  const auto d = single(replaced(sim_board_text(), "method = \"fused\"", "method = \"fusde\""));
  EXPECT_EQ(d.message, "'method' in [localization] must be one of 'odometry', 'fused', 'multi_hypothesis', found 'fusde'");
  EXPECT_EQ(d.hint, "did you mean 'fused'?");
}

TEST(Board, InvalidTomlGivesTheParsersPosition) {
  const std::string text = replaced(sim_board_text(), "wheel_base_m = 0.15", "wheel_base_m = = 0.15");
  const auto d = single(text);
  EXPECT_THAT(d.message, HasSubstr("not valid TOML"));
  EXPECT_EQ(d.position.line, line_of(text, "wheel_base_m = ="));
}

TEST(Board, UnknownTasksAndTasksWithoutTheirDevices) {
  auto d = single(replaced(sim_board_text(), "head         =", "haed         ="));
  EXPECT_EQ(d.message, "unknown task 'haed' in [executive.tasks]");
  EXPECT_EQ(d.hint, "did you mean 'head'?");

  std::string text = sim_board_text();
  const auto from = text.find("[devices.pan_tilt]");
  text.erase(from);
  d = single(text);
  EXPECT_EQ(d.message, "task 'head' needs the device 'pan_tilt', which the board lacks");
}

TEST(Board, TaskOffsetsAndBudgetsMustFitTheirPeriod) {
  auto d = single(replaced(sim_board_text(), "motion       = { divisor = 4 }", "motion       = { divisor = 4, offset = 4 }"));
  EXPECT_EQ(d.message, "'offset' in [executive.tasks.motion] must be less than its divisor 4, found 4");
  d = single(replaced(sim_board_text(), "motion       = { divisor = 4 }", "motion       = { divisor = 4, budget_us = 20001 }"));
  EXPECT_EQ(d.message,
            "the rate group of 'motion' (divisor 4, offset 0) declares budgets of 20001 us, more than its period of 20000 us");
  // Budgets add up within a group: two tasks of 12 ms each do not fit a 20 ms period.
  std::string text = replaced(sim_board_text(), "motion       = { divisor = 4 }", "motion       = { divisor = 4, budget_us = 12000 }");
  text = replaced(text, "compass      = { divisor = 4, offset = 1 }", "compass      = { divisor = 4, budget_us = 12000 }");
  d = single(text);
  EXPECT_EQ(d.message,
            "the rate group of 'compass', 'motion' (divisor 4, offset 0) declares budgets of 24000 us, more than its period of 20000 us");
  d = single(replaced(sim_board_text(), "compass      = { divisor = 4, offset = 1 }", "compass      = { divisor = 4, thread = \"own\" }"));
  EXPECT_EQ(d.message, "tasks 'compass' and 'motion' share a rate group (same divisor and offset) but not their thread ('own' and 'tick')");
}

TEST(Board, OnlyTasksWithoutActuatorsMayRunInTheirOwnThread) {
  const auto d = single(replaced(sim_board_text(), "motion       = { divisor = 4 }", "motion       = { divisor = 3, thread = \"own\" }"));
  EXPECT_EQ(d.message, "task 'motion' cannot run in a thread of its own: it commands an actuator or shares a device "
                       "with another task");
  EXPECT_TRUE(diagnose(replaced(sim_board_text(), "compass      = { divisor = 4, offset = 1 }",
                                "compass      = { divisor = 4, offset = 1, thread = \"own\" }")).empty());
}

TEST(Board, RequiredTasksMustBeThere) {
  const auto d = single(replaced(sim_board_text(), "localization = { divisor = 10, offset = 3, thread = \"own\" }", ""));
  EXPECT_EQ(d.message, "[executive.tasks] is missing the task 'localization'");
}

TEST(Board, APathOutsideTheFieldIsAnError) {
  const auto d = single(replaced(sim_board_text(), "[0.6, 0.35]", "[2.6, 0.35]"));
  EXPECT_EQ(d.message, "'path' point 2 in [motion] is outside the field 'ballblaster' (1.83 m x 1.22 m, centred on the origin)");
}

TEST(Board, CrossKeyChecksOfADevice) {
  auto d = single(replaced(sim_board_text(), "pan_min_deg = -100.0", "pan_min_deg = 150.0"));
  EXPECT_EQ(d.message, "'pan_max_deg' in [devices.pan_tilt] must exceed pan_min_deg");
  d = single(replaced(sim_board_text(), "positions = [[0.1, 0.03], [0.1, -0.03]]", "positions = [[0.1, 0.03]]"));
  EXPECT_EQ(d.message, "'positions' in [devices.ball_sensors] needs one point per channel: 2 channels, 1 points");
}

TEST(Board, AMissingFieldSuggestsAKnownOne) {
  const auto d = single(replaced(sim_board_text(), "field = \"ballblaster\"", "field = \"ballblastr\""));
  EXPECT_THAT(d.message, HasSubstr("field 'ballblastr' not found"));
  EXPECT_EQ(d.hint, "did you mean 'ballblaster'?");
}

TEST(Board, AnUnknownTopLevelTable) {
  const auto d = single(sim_board_text() + "\n[devcies.extra]\nbackend = \"sim\"\n");
  EXPECT_EQ(d.message, "unknown key 'devcies' in the board file");
  EXPECT_EQ(d.hint, "did you mean 'devices'?");
}

TEST(Board, EveryErrorIsReportedInOneGo) {
  std::string text = replaced(sim_board_text(), "wheel_base_m = 0.15", "wheel_base_m = -1.0");
  text = replaced(text, "noise_deg = 1.5", "noise_dg = 1.5");
  text = replaced(text, "rate_hz = 20.0", "rate_hz = true");
  EXPECT_EQ(diagnose(text).size(), 3u);
}

namespace {
// The built-in registry plus a compass backend that is not `sim`, so that --sim has
// something to switch. Its factory is never called by these tests.
boards::Registry with_serial_compass() {
  boards::Registry r = boards::Registry::builtin();
  r.add_backend({touchline::hal::DeviceKind::compass, "serialcompass",
                 {boards::required_string("device", "the serial port")}, false,
                 [](const boards::DeviceSpec&, boards::BuildContext&) -> std::unique_ptr<touchline::hal::Device> {
                   return nullptr;
                 },
                 "a compass on a serial port", {}});
  return r;
}
const std::string kSerialCompass =
    "[devices.compass]\nbackend = \"serialcompass\"\ndevice = \"/dev/ttyUSB0\"\n\n[devices.compass.sim]\nnoise_deg = 4.0\n";
}  // namespace

TEST(Board, SimSwitchesADeviceToItsSimBackend) {
  const auto registry = with_serial_compass();
  std::string text = sim_board_text();
  const auto from = text.find("[devices.compass]");
  text.replace(from, text.find("[devices.sonar]") - from, kSerialCompass + "\n");
  TempBoardDir dir;
  const auto path = dir.write("board.toml", text);

  const auto real = boards::load_board(path, {{}, &registry});
  EXPECT_EQ(real.device("compass")->backend, "serialcompass");
  EXPECT_EQ(real.device("compass")->backend_params.string("device"), "/dev/ttyUSB0");
  EXPECT_FALSE(real.all_simulated());

  const auto switched = boards::load_board(path, {{"compass"}, &registry});
  const auto* compass = switched.device("compass");
  EXPECT_EQ(compass->backend, "sim");
  EXPECT_EQ(compass->board_backend, "serialcompass");
  EXPECT_DOUBLE_EQ(compass->backend_params.number("noise_deg"), 4.0);  // from [devices.compass.sim]
  EXPECT_DOUBLE_EQ(compass->backend_params.number("rate_hz"), 20.0);   // the sim backend's default
  EXPECT_FALSE(compass->backend_params.has("device"));
  EXPECT_TRUE(switched.all_simulated());
  EXPECT_THAT(boards::describe_board(switched),
              HasSubstr("[devices.compass]  # compass, switched from 'serialcompass' by --sim\nbackend = \"sim\"\n"));

  // A typo in the sim table is found whether or not --sim is given.
  const auto bad = diagnose(replaced(text, "noise_deg = 4.0", "noise_dge = 4.0"), {{}, &registry});
  ASSERT_EQ(bad.size(), 1u);
  EXPECT_EQ(bad[0].message, "unknown key 'noise_dge' in [devices.compass.sim]");
}

TEST(Board, SimRunsTheSimBackendsChecksAfterSwitching) {
  boards::Registry r = boards::Registry::builtin();
  r.add_backend({touchline::hal::DeviceKind::digital_inputs, "gpio", {}, false,
                 [](const boards::DeviceSpec&, boards::BuildContext&) -> std::unique_ptr<touchline::hal::Device> {
                   return nullptr;
                 },
                 "lines on a GPIO chip", {}});
  std::string text = replaced(sim_board_text(), "[devices.ball_sensors]\nbackend = \"sim\"",
                              "[devices.ball_sensors]\nbackend = \"gpio\"");
  text = replaced(text, "positions = [[0.1, 0.03], [0.1, -0.03]]\nrange_m = 0.05",
                  "[devices.ball_sensors.sim]\npositions = [[0.1, 0.03]]");
  EXPECT_TRUE(diagnose(text, {{}, &r}).empty());  // gpio has no positions to check
  const auto d = single(text, {{"ball_sensors"}, &r});
  EXPECT_EQ(d.message, "'positions' in [devices.ball_sensors] needs one point per channel: 2 channels, 1 points");
}

TEST(Board, ADifferentialDriveHasTwoWheels) {
  const auto d = single(replaced(sim_board_text(), "wheel_radius_m = 0.025", "wheel_count = 3\nwheel_radius_m = 0.025"));
  EXPECT_EQ(d.message, "'wheel_count' in [devices.drive] must be 2 for a differential drive");
}

TEST(Board, AnOmniBaseNeedsItsRadiusAndOneAnglePerWheel) {
  const std::string omni = replaced(sim_board_text(), "wheel_radius_m = 0.025",
                                    "base = \"omni\"\nwheel_count = 3\nwheel_angles_deg = [60, 180]\nwheel_radius_m = 0.025");
  const auto diags = diagnose(omni);
  ASSERT_EQ(diags.size(), 2u);
  EXPECT_EQ(diags[0].message, "'base_radius_m' in [devices.drive] is needed for an omni base");
  EXPECT_EQ(diags[1].message, "'wheel_angles_deg' in [devices.drive] must have one angle per wheel (wheel_count = 3)");
}

TEST(Board, OmniWheelsThatCannotDriveEveryWayAreAnError) {
  const std::string omni = replaced(sim_board_text(), "wheel_radius_m = 0.025",
                                    "base = \"omni\"\nwheel_count = 3\nbase_radius_m = 0.2\n"
                                    "wheel_angles_deg = [0, 180, 360]\nwheel_radius_m = 0.025");
  const auto d = single(omni);
  EXPECT_EQ(d.message, "'wheel_angles_deg' in [devices.drive] leaves a direction the base cannot drive (wheels "
                       "parallel?)");
}

TEST(Board, DivisorsWithAHugeLeastCommonMultipleAreAnError) {
  std::string text = replaced(sim_board_text(), "motion       = { divisor = 4 }", "motion       = { divisor = 99991 }");
  text = replaced(text, "compass      = { divisor = 4, offset = 1 }", "compass      = { divisor = 99989, offset = 1 }");
  text = replaced(text, "head         = { divisor = 4, offset = 2 }", "head         = { divisor = 99971, offset = 2 }");
  const auto d = single(text);
  EXPECT_THAT(d.message, HasSubstr("least common multiple beyond 2^32 ticks"));
}

TEST(Board, ABodyTooLargeForTheField) {
  const auto d = single(replaced(sim_board_text(), "radius_error_std = 0.002", "radius_error_std = 0.002\nbody_radius_m = 0.7"));
  EXPECT_THAT(d.message, HasSubstr("'body_radius_m' in [world] is too large for the field 'ballblaster'"));
}

TEST(Board, SimNamesAnUnknownDevice) {
  const auto d = single(sim_board_text(), {{"compas"}});
  EXPECT_EQ(d.file, "--sim");
  EXPECT_EQ(d.message, "the board has no device 'compas'");
  EXPECT_EQ(d.hint, "did you mean 'compass'?");
}

TEST(Board, DescribeMarksDefaults) {
  const auto board = boards::load_board(touchline::testing::source_dir() / "boards" / "sim.toml");
  const auto text = boards::describe_board(board);
  EXPECT_THAT(text, HasSubstr("wheel_count = 2  # default\n"));
  EXPECT_THAT(text, HasSubstr("wheel_radius_m = 0.025\n"));
  EXPECT_THAT(text, HasSubstr("localization = { divisor = 10, offset = 3, budget_us = 0, overrun = \"skip\", thread = \"own\" }  # 20 Hz\n"));
  EXPECT_THAT(text, HasSubstr("channels = [\"ball_left\", \"ball_right\"]\n"));
}

TEST(Board, NearestMatchOnlySuggestsLikelyTypos) {
  EXPECT_EQ(boards::nearest_match("wheel_radus_m", {"wheel_radius_m", "wheel_base_m"}), "wheel_radius_m");
  EXPECT_EQ(boards::nearest_match("zzz", {"wheel_radius_m", "wheel_base_m"}), "");
  EXPECT_EQ(boards::nearest_match("sin", {"sim"}), "sim");
}

TEST(Registry, EveryRoleHasAKindAndEverySimBackendAFactory) {
  const auto& r = boards::Registry::builtin();
  ASSERT_NE(r.role("drive"), nullptr);
  EXPECT_TRUE(r.role("drive")->required);
  for (const auto& b : r.backends()) EXPECT_TRUE(static_cast<bool>(b.make)) << b.name;
  for (auto kind : {touchline::hal::DeviceKind::wheel_drive, touchline::hal::DeviceKind::compass,
                    touchline::hal::DeviceKind::range_sensor, touchline::hal::DeviceKind::digital_inputs,
                    touchline::hal::DeviceKind::digital_output, touchline::hal::DeviceKind::pan_tilt}) {
    EXPECT_NE(r.backend(kind, "sim"), nullptr) << touchline::hal::to_string(kind);
  }
}

TEST(Board, AnotherRobotOutsideTheFieldOrOnTheStartIsAnError) {
  const std::string outside = replaced(sim_board_text(), "[world]\n", "[world]\nother_robots = [[0.5, 0.2], [5.0, 0.0]]\n");
  EXPECT_THAT(single(outside).message, HasSubstr("'other_robots' in [world]: robot 2 is outside the field"));
  const std::string on_start = replaced(sim_board_text(), "[world]\n", "[world]\nother_robots = [[-0.6, -0.3]]\n");
  EXPECT_EQ(single(on_start).message, "'other_robots' in [world]: robot 1 stands where the robot starts");
}

namespace {
std::string with_dynamixel_head(const std::string& extra) {
  return replaced(sim_board_text(), "[devices.pan_tilt]\nbackend = \"sim\"\n",
                  "[devices.pan_tilt]\nbackend = \"dynamixel\"\n" + extra);
}
}  // namespace

TEST(Board, ADynamixelHeadOnTheEmulatorRunsInVirtualTime) {
  TempBoardDir dir;
  const auto emulated = boards::load_board(dir.write("a.toml", with_dynamixel_head("port = \"emulator:AX-12A:1,AX-12A:2\"\n")));
  EXPECT_TRUE(emulated.device("pan_tilt")->virtual_time);
  EXPECT_TRUE(emulated.all_simulated());
  const auto real = boards::load_board(dir.write("b.toml", with_dynamixel_head("port = \"/dev/ttyUSB0\"\n")));
  EXPECT_FALSE(real.device("pan_tilt")->virtual_time);
  EXPECT_FALSE(real.all_simulated());
}

TEST(Board, ADynamixelHeadsMistakesAreNamed) {
  EXPECT_EQ(single(with_dynamixel_head("port = \"emulator:AX-12A:1,AX-12A:2\"\nmodel = \"AX-99\"\n")).message,
            "'model' in [devices.pan_tilt] is not a protocol 1.0 model touchline knows (AX-12A, AX-18A, MX-28)");
  EXPECT_EQ(single(with_dynamixel_head("port = \"emulator:AX-12A:1,AX-12A:3\"\n")).message,
            "'port' in [devices.pan_tilt] has no servo with the tilt_id 2");
  EXPECT_EQ(single(with_dynamixel_head("port = \"emulator:AX-12A:1,AX-12A:2\"\ntilt_id = 1\n")).message,
            "'tilt_id' in [devices.pan_tilt] must differ from pan_id");
  EXPECT_THAT(single(with_dynamixel_head("port = \"emulator:AX-12A:1,AX-18A:2\"\n")).message,
              HasSubstr("emulates a AX-18A as ID 2, the board's model is AX-12A"));
  EXPECT_THAT(single(with_dynamixel_head("port = \"emulator:AX-12A\"\n")).message, HasSubstr("'port' in [devices.pan_tilt]"));
  EXPECT_EQ(single(with_dynamixel_head("")).message, "[devices.pan_tilt] is missing 'port' (a string)");
}

TEST(Board, AV4l2CameraRunsOnTheRealClockAndItsControlsAreChecked) {
  const auto v4l2 = [](const std::string& extra) {
    return sim_board_text() + "\n[devices.front_camera]\nbackend = \"v4l2\"\ndevice = \"/dev/video0\"\n" + extra;
  };
  TempBoardDir dir;
  const auto board = boards::load_board(dir.write("cam.toml", v4l2("auto_exposure = false\nexposure = 150\n")));
  EXPECT_EQ(board.device("front_camera")->backend, "v4l2");
  EXPECT_FALSE(board.all_simulated());
  EXPECT_EQ(single(v4l2("auto_exposure = true\nexposure = 150\n")).message,
            "'exposure' in [devices.front_camera] is ignored while auto_exposure is true (set auto_exposure = false)");
  EXPECT_EQ(single(v4l2("exposure = \"150\"\n")).message,
            "'exposure' in [devices.front_camera] must be an integer, found a string");
}

TEST(Board, AnNmeaCompassValidatesAndSaysWhenItsPortIsMissing) {
  const std::string text = replaced(sim_board_text(), "[devices.compass]\nbackend = \"sim\"\n",
                                    "[devices.compass]\nbackend = \"nmea\"\nport = \"/dev/ttyNOPE7\"\n"
                                    "declination_deg = 2.5\n[devices.compass.sim]\n");
  TempBoardDir dir;
  const auto board = boards::load_board(dir.write("nmea.toml", text));
  EXPECT_EQ(board.device("compass")->backend, "nmea");
  EXPECT_EQ(board.device("compass")->backend_params.integer("baud"), 4800);
  EXPECT_FALSE(board.all_simulated());
  boards::RunOptions o;
  o.duration_s = 0.1;
  try {
    (void)boards::run_robot(board, o);
    ADD_FAILURE() << "a compass on a missing port must not run";
  } catch (const boards::RunError& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("/dev/ttyNOPE7"));
  }
  // --sim compass switches it back, with the [devices.compass.sim] keys.
  const auto switched = boards::load_board(dir.write("nmea2.toml", text), {{"compass"}, nullptr});
  EXPECT_TRUE(switched.all_simulated());
}

TEST(Board, ADriveWhoseLoopsRunInSoftwareNeedsTheWheelsTask) {
  const std::string text = replaced(sim_board_text(), "wheels       = { divisor = 1 }", "");
  const auto d = single(text);
  EXPECT_THAT(d.message, HasSubstr("no 'wheels' task"));
  EXPECT_THAT(d.hint, HasSubstr("wheels = { divisor = 1 }"));
  // With the world closing the loops the task is not needed.
  const std::string world = replaced(text, "loop = \"pid\"", "loop = \"world\"");
  EXPECT_TRUE(diagnose(world).empty());
}

TEST(Board, TheSoftwareLoopKeysAreValidated) {
  const auto d = single(replaced(sim_board_text(), "loop = \"pid\"", "loop = \"pdi\""));
  EXPECT_THAT(d.message, HasSubstr("'loop'"));
  const auto aw = single(replaced(sim_board_text(), "kp = 0.05", "anti_windup = \"clamp\""));
  EXPECT_THAT(aw.message, HasSubstr("'anti_windup'"));
}

namespace {
// boards/sim.toml with its drive on the robot's own PWM and GPIO lines.
std::string pid_drive_board() {
  return replaced(sim_board_text(), "backend = \"sim\"\nwheel_radius_m = 0.025",
                  "backend = \"pid\"\n"
                  "pwm_chip = 0\n"
                  "pwm_channels = [0, 1]\n"
                  "direction_chip = \"gpiochip0\"\n"
                  "direction_lines = [\"GPIO5\", \"GPIO6\"]\n"
                  "encoder_chip = \"gpiochip0\"\n"
                  "encoder_a = [\"GPIO17\", \"GPIO22\"]\n"
                  "encoder_b = [\"GPIO18\", \"GPIO23\"]\n"
                  "mirrored = [\"right\"]\n"
                  "wheel_radius_m = 0.025");
}
}  // namespace

TEST(Board, ThePidDriveValidatesAndChecksOneLinePerWheel) {
  // The sim drive's loop key is not a pid key: drop it.
  const std::string text = replaced(pid_drive_board(), "loop = \"pid\"", "");
  EXPECT_TRUE(diagnose(text).empty()) << diagnose(text)[0].format();
  const auto d = single(replaced(text, "encoder_b = [\"GPIO18\", \"GPIO23\"]", "encoder_b = [\"GPIO18\"]"));
  EXPECT_EQ(d.message, "'encoder_b' in [devices.drive] needs one entry per wheel: 2 wheels, 1 entries");
  const auto m = single(replaced(text, "mirrored = [\"right\"]", "mirrored = [\"rigth\"]"));
  EXPECT_THAT(m.message, HasSubstr("names no wheel 'rigth'; the wheels are left, right"));
}

// The commented `hid` alternative of boards/webcam.toml, uncommented in place of the sim
// compass: it validates, and running it with no such device fails naming the ids.
TEST(Board, TheHidCompassAlternativeOfTheWebcamBoardValidatesAndNamesItsMissingDevice) {
  const auto source = touchline::testing::source_dir() / "boards" / "webcam.toml";
  std::ifstream in(source);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string sim = "backend = \"sim\"\nbias_deg = 2.0\nnoise_deg = 1.5\nrate_hz = 20.0\n";
  const auto at = text.find("[devices.compass]\n" + sim);
  ASSERT_NE(at, std::string::npos);
  text.erase(at + std::string("[devices.compass]\n").size(), sim.size());
  for (const char* key : {"backend", "device", "layout", "declination_deg", "noise_deg"}) {
    const auto commented = text.find(std::string("# ") + key + " ", at);
    ASSERT_NE(commented, std::string::npos) << key;
    text.erase(commented, 2);
  }
  TempBoardDir dir;
  const auto board = boards::load_board(dir.write("webcam-hid.toml", text));
  const auto* compass = board.device("compass");
  ASSERT_NE(compass, nullptr);
  EXPECT_EQ(compass->backend, "hid");
  EXPECT_EQ(compass->backend_params.string("device"), "hid:16c0:05df");
  EXPECT_EQ(compass->backend_params.string("layout"), "touchline");
  EXPECT_DOUBLE_EQ(compass->backend_params.number("stale_after_s"), 0.5);  // a default
  // With the camera simulated, the compass is the one real device, and it is not here.
  const auto run_board = boards::load_board(dir.write("webcam-hid2.toml", text), {{"head_camera"}, nullptr});
  boards::RunOptions o;
  o.duration_s = 0.1;
  try {
    (void)boards::run_robot(run_board, o);
    ADD_FAILURE() << "a compass with no device must not run";
  } catch (const boards::RunError& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("compass: no HID device 16c0:05df; present: "));
  }
}

TEST(Board, AHidCompassValidatesAndSaysWhichDeviceIsMissing) {
  const auto hid = [](const std::string& keys) {
    return replaced(sim_board_text(), "[devices.compass]\nbackend = \"sim\"\n",
                    "[devices.compass]\nbackend = \"hid\"\n" + keys + "[devices.compass.sim]\n");
  };
  TempBoardDir dir;
  const auto board = boards::load_board(dir.write("hid.toml", hid("device = \"hid:16c0:05df:TL-404\"\nlayout = \"hid_sensor\"\n")));
  EXPECT_EQ(board.device("compass")->backend, "hid");
  EXPECT_FALSE(board.all_simulated());
  boards::RunOptions o;
  o.duration_s = 0.1;
  try {
    (void)boards::run_robot(board, o);
    ADD_FAILURE() << "a compass with no device must not run";
  } catch (const boards::RunError& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("no HID device 16c0:05df serial TL-404; present: "));
  }
  // --sim compass switches it back.
  EXPECT_TRUE(boards::load_board(dir.write("hid2.toml", hid("device = \"/dev/hidraw9\"\n")), {{"compass"}, nullptr})
                  .all_simulated());
  // Bad keys, each named.
  EXPECT_EQ(single(hid("device = \"16c0:05df\"\n")).message,
            "'device' in [devices.compass] expected \"hid:VVVV:PPPP\", \"hid:VVVV:PPPP:SERIAL\" or a /dev/hidraw path");
  EXPECT_THAT(single(hid("device = \"hid:16c0:5df\"\n")).message, HasSubstr("four hex digits each"));
  EXPECT_THAT(single(hid("device = \"hid:16c0:05df\"\nlayout = \"sensor\"\n")).message, HasSubstr("layout"));
  EXPECT_THAT(single(hid("device = \"hid:16c0:05df\"\nlayout = \"hid_sensor\"\nhard_iron_x_ut = 3.0\n")).message,
              HasSubstr("applies to layout \"touchline\" only"));
  EXPECT_THAT(single(hid("layout = \"touchline\"\n")).message, HasSubstr("missing 'device'"));
}

TEST(Board, AUsbNameIsCheckedWhereverAPortOrDeviceIsNamed) {
  // The Dynamixel port, the NMEA compass's port and the V4L2 camera's device.
  const auto dxl = single(with_dynamixel_head("port = \"usb:403:6014\"\n"));
  EXPECT_EQ(dxl.message,
            "'port' in [devices.pan_tilt] is not a valid USB name: 'usb:403:6014': the vendor id '403' is not 4 hex digits "
            "(expected usb:VVVV:PPPP[:SERIAL], e.g. usb:0403:6014)");
  EXPECT_GT(dxl.position.line, 0) << "the problem points at the line";
  const std::string nmea = replaced(sim_board_text(), "[devices.compass]\nbackend = \"sim\"\n",
                                    "[devices.compass]\nbackend = \"nmea\"\nport = \"usb:0403:6014:\"\n"
                                    "[devices.compass.sim]\n");
  EXPECT_THAT(single(nmea).message, HasSubstr("'port' in [devices.compass] is not a valid USB name: 'usb:0403:6014:': "
                                              "empty serial after the product id"));
  const std::string camera =
      sim_board_text() + "\n[devices.front_camera]\nbackend = \"v4l2\"\ndevice = \"usb:046d\"\n";
  EXPECT_THAT(single(camera).message,
              HasSubstr("'device' in [devices.front_camera] is not a valid USB name: 'usb:046d': no product id"));
  // Well-formed names load (nothing is resolved until the robot is built).
  TempBoardDir dir;
  const auto board = boards::load_board(dir.write("usb.toml", with_dynamixel_head("port = \"usb:0403:6014:FT1\"\n")));
  EXPECT_EQ(board.device("pan_tilt")->backend_params.string("port"), "usb:0403:6014:FT1");
}

// --- GPIO: the ball sensors' meanings and the gpiod backend ---------------------------------

TEST(Board, BallSensorMeaningsAreCheckedOnePerChannel) {
  const std::string channels = "channels = [\"ball_left\", \"ball_right\"]";
  auto d = single(replaced(sim_board_text(), channels, channels + "\nmeanings = [\"ball_held\", \"lift_of\"]"));
  EXPECT_EQ(d.message,
            "'meanings'[1] in [devices.ball_sensors] must be one of 'ball_held', 'reverse_collision', 'lift_off', "
            "found 'lift_of'");
  EXPECT_EQ(d.hint, "did you mean 'lift_off'?");
  d = single(replaced(sim_board_text(), channels, channels + "\nmeanings = [\"ball_held\"]"));
  EXPECT_EQ(d.message, "'meanings' in [devices.ball_sensors] needs one meaning per channel: 2 channels, 1 meanings");
  d = single(replaced(sim_board_text(), channels, channels + "\nmeanings = [\"lift_off\", \"reverse_collision\"]"));
  EXPECT_THAT(d.message, HasSubstr("needs at least one 'ball_held' channel"));
  EXPECT_TRUE(diagnose(replaced(sim_board_text(), channels, channels + "\nmeanings = [\"ball_held\", \"lift_off\"]")).empty());
}

TEST(Board, ThePiBallBlasterBoardLoadsWithItsGpioLines) {
  const auto board = boards::load_board(touchline::testing::source_dir() / "boards" / "pi-ballblaster.toml");
  EXPECT_FALSE(board.all_simulated());
  const auto* balls = board.device("ball_sensors");
  ASSERT_NE(balls, nullptr);
  EXPECT_EQ(balls->backend, "gpiod");
  EXPECT_EQ(balls->backend_params.string("chip"), "gpiochip0");
  EXPECT_EQ(balls->backend_params.strings("lines").size(), 4u);
  EXPECT_EQ(boards::ball_sensor_meanings(*balls),
            (std::vector<std::string>{"ball_held", "ball_held", "reverse_collision", "lift_off"}));
  EXPECT_EQ(balls->backend_params.integer("debounce_us"), 2000);
  EXPECT_EQ(board.device("roller")->backend, "gpiod");
  EXPECT_EQ(board.device("compass")->backend, "nmea");
}

TEST(Board, GpiodBackendKeysAreChecked) {
  const std::string sim_balls =
      "backend = \"sim\"\nchannels = [\"ball_left\", \"ball_right\"]   # the two detectors across the roller\npositions = [[0.1, 0.03], [0.1, -0.03]]\nrange_m = 0.05";
  const std::string gpiod = "backend = \"gpiod\"\nchannels = [\"ball_left\", \"ball_right\"]\nchip = \"gpiochip0\"\n";
  auto d = single(replaced(sim_board_text(), sim_balls, gpiod + "lines = [\"GPIO17\"]"));
  EXPECT_EQ(d.message, "'lines' in [devices.ball_sensors] needs one line per channel: 2 channels, 1 lines");
  d = single(replaced(sim_board_text(), sim_balls, gpiod + "lines = [\"17\", \"27\"]\nbias = \"pullup\""));
  EXPECT_THAT(d.message, HasSubstr("'bias' in [devices.ball_sensors] must be one of 'as-is', 'disable', 'pull-up', 'pull-down'"));
  EXPECT_EQ(d.hint, "did you mean 'pull-up'?");
  d = single(replaced(sim_board_text(), sim_balls, gpiod + "lines = [\"17\", \"27\"]\ndebounce_us = -1"));
  EXPECT_THAT(d.message, HasSubstr("'debounce_us'"));
  d = single(replaced(sim_board_text(), "[devices.roller]\nbackend = \"sim\"", "[devices.roller]\nbackend = \"gpiod\"\nchip = \"gpiochip0\""));
  EXPECT_THAT(d.message, HasSubstr("'line'"));
}

// --- [vision]: the camera task's colour table, lens and features ---------------------------

TEST(Board, VisionNeedsOneColourTableSource) {
  const std::string boxes_start = "orange_hsi = [10.0, 35.0, 0.6, 1.0]\n";
  const std::string all_boxes = boxes_start + "yellow_hsi = [40.0, 70.0, 0.5, 1.0]\ngreen_hsi = [100.0, 160.0, 0.4, 1.0]\n"
                                "blue_hsi = [200.0, 250.0, 0.5, 1.0]\nwhite_hsi = [0.0, 360.0, 0.0, 0.12, 0.8, 1.0]\n";
  const std::string none = replaced(sim_board_text(), all_boxes, "");
  auto d = single(none);
  EXPECT_THAT(d.message, HasSubstr("the camera task needs a colour table"));
  EXPECT_THAT(d.hint, HasSubstr("touchline vision train"));
  // Both a file and boxes.
  d = single(replaced(sim_board_text(), boxes_start, boxes_start + "table = \"field.lut\"\n"));
  EXPECT_THAT(d.message, HasSubstr("gives both a table file and"));
  // A table file that is not there, or not a table.
  d = single(replaced(none, "[vision]", "[vision]\ntable = \"missing.lut\""));
  EXPECT_THAT(d.message, HasSubstr("the colour table does not load"));
  EXPECT_THAT(d.message, HasSubstr("missing.lut"));
  EXPECT_EQ(d.position.line, line_of(replaced(none, "[vision]", "[vision]\ntable = \"missing.lut\""), "table ="));
  // A box of the wrong shape.
  d = single(replaced(sim_board_text(), boxes_start, "orange_hsi = [10.0, 35.0, 0.6]\n"));
  EXPECT_THAT(d.message, HasSubstr("orange_hsi: expected [h_min_deg, h_max_deg, s_min, s_max]"));
  EXPECT_THAT(d.message, HasSubstr("found [10.0, 35.0, 0.6]"));
  d = single(replaced(sim_board_text(), boxes_start, "orange_hsi = [10.0, 35.0, 0.9, 0.6]\n"));
  EXPECT_THAT(d.message, HasSubstr("each minimum at most its maximum"));
}

TEST(Board, VisionLoadsATrainedTableBesideTheBoard) {
  TempBoardDir dir;
  const std::string all_boxes = "orange_hsi = [10.0, 35.0, 0.6, 1.0]\nyellow_hsi = [40.0, 70.0, 0.5, 1.0]\n"
                                "green_hsi = [100.0, 160.0, 0.4, 1.0]\nblue_hsi = [200.0, 250.0, 0.5, 1.0]\n"
                                "white_hsi = [0.0, 360.0, 0.0, 0.12, 0.8, 1.0]\n";
  const auto from_boxes = boards::load_board(dir.write("boxes.toml", sim_board_text()));
  const auto boxes = boards::vision_table(from_boxes);
  boxes.save(dir.path() / "field.lut");
  const auto board = boards::load_board(
      dir.write("table.toml", replaced(sim_board_text(), all_boxes, "table = \"field.lut\"\n")));
  EXPECT_EQ(boards::vision_table(board).cells(), boxes.cells());
  // Not a table: the loader's own message, at the key's line.
  dir.write("bad.lut", "not a table");
  const auto d = single(replaced(sim_board_text(), all_boxes, "table = \"" + (dir.path() / "bad.lut").string() + "\"\n"));
  EXPECT_THAT(d.message, HasSubstr("the colour table does not load"));
}

TEST(Board, VisionTakesTheCamerasCalibrationFile) {
  TempBoardDir dir;
  const std::string camera = "[devices.head_camera]              # on the pan/tilt head\nbackend = \"sim\"\n";
  dir.write("c270.toml", "[camera]\nwidth = 320\nheight = 240\nfx = 290.5\ncx = 161.0\ncy = 118.5\nk1 = -0.1\n");
  const auto board = boards::load_board(
      dir.write("board.toml", replaced(sim_board_text(), camera, camera + "calibration = \"c270.toml\"\n")));
  const auto k = boards::vision_camera(board, "head_camera");
  EXPECT_EQ(k.fx, 290.5);
  EXPECT_EQ(k.fy, 290.5);
  EXPECT_EQ(k.cx, 161.0);
  EXPECT_EQ(k.k1, -0.1);
  EXPECT_EQ(boards::vision_pipeline_config(board, "head_camera").camera.fx, 290.5);
  // Without one, a distortion-free lens of hfov_deg.
  const auto plain = boards::vision_camera(boards::load_board(dir.write("plain.toml", sim_board_text())), "head_camera");
  EXPECT_NEAR(plain.fx, 160.0 / std::tan(touchline::hal::deg_to_rad(30.0)), 1e-9);
  // A calibration of another size, one that is missing, one with a bad key.
  dir.write("vga.toml", "[camera]\nwidth = 640\nheight = 480\nfx = 580.0\ncx = 320.0\ncy = 240.0\n");
  auto d = single(replaced(sim_board_text(), camera, camera + "calibration = \"" + (dir.path() / "vga.toml").string() + "\"\n"));
  EXPECT_EQ(d.message, "the calibration is for 640 x 480 frames, the camera gives 320 x 240");
  d = single(replaced(sim_board_text(), camera, camera + "calibration = \"nowhere.toml\"\n"));
  EXPECT_THAT(d.message, HasSubstr("the camera calibration does not load"));
  EXPECT_EQ(d.hint, "write one with `touchline calibrate camera`");
  dir.write("bad.toml", "[camera]\nwidth = 320\nheight = 240\nfx = \"wide\"\ncx = 160.0\ncy = 120.0\n");
  d = single(replaced(sim_board_text(), camera, camera + "calibration = \"" + (dir.path() / "bad.toml").string() + "\"\n"));
  EXPECT_THAT(d.message, HasSubstr("bad.toml:4: fx: expected a finite number, found a string"));
}

TEST(Board, VisionChecksTheCameraFormatFeaturesAndHeadTask) {
  auto d = single(replaced(sim_board_text(), "pixel_format = \"yuyv\"", "pixel_format = \"mjpeg\""));
  EXPECT_EQ(d.message, "the camera task's vision reads YUYV frames; head_camera asks for 'mjpeg'");
  d = single(replaced(sim_board_text(), "sampling_step = 4", "sampling_step = 4\nfeatures = [\"ball\", \"poles\"]"));
  EXPECT_EQ(d.message, "features has 'poles' but the field has none");
  d = single(replaced(sim_board_text(), "sampling_step = 4", "features = [\"ball\", \"lines\"]"));
  EXPECT_THAT(d.message, HasSubstr("must be one of 'ball', 'goals', 'poles', 'beacons', found 'lines'"));
  d = single(replaced(sim_board_text(), "head         = { divisor = 4, offset = 2 }    # 50 Hz: sweep the pan/tilt head\n", ""));
  EXPECT_THAT(d.message, HasSubstr("the head camera's bearings need the head's angles"));
  // Features default to what the field has: the Ball Blaster field's ball and goals.
  const auto board = boards::load_board(touchline::testing::source_dir() / "boards" / "sim.toml");
  const auto c = boards::vision_pipeline_config(board, "head_camera");
  EXPECT_EQ(c.goals.size(), 2u);
  EXPECT_TRUE(c.poles.empty());
  EXPECT_FALSE(c.beacons);
  EXPECT_EQ(c.camera_height_m, 0.15);
  EXPECT_EQ(c.camera_forward_m, 0.05);
  EXPECT_TRUE(c.floor_rules);
}

TEST(Board, AComparedMethodNeedsWhatItRunsOn) {
  auto d = single(replaced(sim_board_text(), "method = \"fused\"", "method = \"odometry\""));
  EXPECT_EQ(d.message, "compare runs beside a filter (method fused or multi_hypothesis), but method is 'odometry'");
  d = single(replaced(sim_board_text(), "camera       = { divisor = 10, offset = 4, thread = \"own\" }", ""));
  EXPECT_THAT(d.message, HasSubstr("the Ball Blaster EKF triangulates the camera task's goal corners"));
  d = single(replaced(sim_board_text(), "compare = [\"ballblaster\"]", "compare = [\"balblaster\"]"));
  EXPECT_THAT(d.message, HasSubstr("'compare'[0] in [localization] must be one of 'ballblaster'"));
  EXPECT_THAT(d.message, HasSubstr("found 'balblaster'"));
}

TEST(Board, TheErsowMethodNeedsTheOmniCameraTask) {
  const auto d = single(replaced(sim_board_text(), "compare = [\"ballblaster\"]", "compare = [\"ersow\"]"));
  EXPECT_THAT(d.message, HasSubstr("the ERSOW method fixes from the omni camera task's L corners, but "
                                   "[executive.tasks] has no 'omni_camera' task"));
  EXPECT_THAT(d.hint, HasSubstr("omni_camera = { divisor = 40"));
}

TEST(Board, TheErsowMethodsCalibrationMustLoad) {
  // A fitted form needs its file; a file that is not there is a run error naming it.
  auto board = boards::load_board(touchline::testing::source_dir() / "boards" / "sim-ersow.toml");
  auto entry = board.localization.entries().at("ersow_range_file");
  entry.value = boards::ParamValue(std::string("calibration/none.toml"));
  board.localization.set("ersow_range_file", entry);
  try {
    boards::Robot robot(board, {});
    ADD_FAILURE() << "no error";
  } catch (const boards::RunError& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("calibration/none.toml"));
  }
  entry.value = boards::ParamValue(std::string("calibration/sim-ersow-omni.toml"));
  board.localization.set("ersow_range_file", entry);
  auto form = board.localization.entries().at("ersow_range");
  form.value = boards::ParamValue(std::string("linear"));
  board.localization.set("ersow_range", form);
  EXPECT_NO_THROW(boards::Robot(board, {}));  // the paper's line is in the file too
}

TEST(Board, OnlyAComparedPaperMethodIsFused) {
  auto d = single(replaced(sim_board_text(), "compare = [\"ballblaster\"]", "compare = [\"ballblaster\"]\nfuse = [\"ballblaster\"]"));
  EXPECT_EQ(d.message, "fuse: 'ballblaster' is not a paper method");
}

namespace {
std::string ballblaster_board_text() {
  std::ifstream in(touchline::testing::source_dir() / "boards" / "sim-ballblaster.toml");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
}  // namespace

TEST(Board, TheStrategyBoardLoadsWithoutAMotionPath) {
  const auto board = boards::load_board(touchline::testing::source_dir() / "boards" / "sim-ballblaster.toml");
  EXPECT_EQ(board.task("motion"), nullptr);
  ASSERT_NE(board.task("strategy"), nullptr);
  EXPECT_EQ(board.strategy.string("attack_goal"), "yellow");
  EXPECT_EQ(board.strategy.string("kind"), "ballblaster");
  EXPECT_FALSE(board.motion.has("path"));
}

TEST(Board, AStrategyNeedsAGoalOfTheFieldAndOneTaskThatDrives) {
  auto d = single(replaced(ballblaster_board_text(), "attack_goal = \"yellow\"", "attack_goal = \"red\""));
  EXPECT_EQ(d.message, "attack_goal 'red' is not a goal of field 'ballblaster'");
  EXPECT_EQ(d.hint, "its goals: blue, yellow");
  EXPECT_EQ(d.position.line, line_of(ballblaster_board_text(), "attack_goal = \"yellow\""));
  d = single(replaced(replaced(ballblaster_board_text(), "strategy     = { divisor = 4 }",
                               "strategy     = { divisor = 4 }\nmotion = { divisor = 4, offset = 2 }"),
                      "[strategy]\n", "[motion]\npath = [[0.0, 0.0], [0.5, 0.0]]\n\n[strategy]\n"));
  EXPECT_EQ(d.message, "tasks 'motion' and 'strategy' both drive the wheels; a board has one of them");
  d = single(replaced(ballblaster_board_text(), "strategy     = { divisor = 4 }", ""));
  EXPECT_EQ(d.message, "[executive.tasks] has no task that drives: neither 'motion' nor 'strategy'");
  d = single(replaced(ballblaster_board_text(), "attack_goal = \"yellow\"\n", ""));
  EXPECT_EQ(d.message, "[strategy] is missing 'attack_goal' (a string)");
  d = single(replaced(ballblaster_board_text(), "sensors      = { divisor = 2, offset = 1 }", ""));
  EXPECT_THAT(d.message, HasSubstr("the strategy knows it holds the ball from the ball sensors"));
}
