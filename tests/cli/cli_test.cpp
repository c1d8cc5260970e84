// The touchline command: exit codes, messages on stderr, files it writes.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <grp.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>

#include "png_decode.hpp"
#include "temp_board.hpp"

using ::testing::HasSubstr;
using touchline::testing::replaced;
using touchline::testing::sim_board_text;
using touchline::testing::TempBoardDir;

namespace {

struct Outcome {
  int status = -1;
  std::string out;
  std::string err;
};

// Runs the touchline binary with `args` (shell words), capturing stdout and stderr;
// `prefix` goes before the binary (setpriv, to run as another user).
Outcome touchline_cli(const std::string& args, const std::string& prefix = "") {
  TempBoardDir scratch;
  const auto out_file = scratch.path() / "stdout";
  const auto err_file = scratch.path() / "stderr";
  const std::string command = std::string("cd '") + TOUCHLINE_SOURCE_DIR + "' && " + prefix + "'" + TOUCHLINE_BINARY + "' " + args +
                              " >'" + out_file.string() + "' 2>'" + err_file.string() + "' </dev/null";
  const int raw = std::system(command.c_str());
  auto slurp = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(out_file), slurp(err_file)};
}

}  // namespace

TEST(Cli, VersionAndHelp) {
  auto r = touchline_cli("--version");
  EXPECT_EQ(r.status, 0);
  EXPECT_THAT(r.out, HasSubstr("touchline 0.1.0"));
  r = touchline_cli("--help");
  EXPECT_EQ(r.status, 0);
  EXPECT_THAT(r.out, HasSubstr("check-board"));
  for (const char* sub : {"run", "check-board", "backends"}) {
    r = touchline_cli(std::string(sub) + " --help");
    EXPECT_EQ(r.status, 0) << sub;
    EXPECT_THAT(r.out, HasSubstr("Usage")) << sub;
  }
  r = touchline_cli("run --help");
  EXPECT_THAT(r.out, HasSubstr("--sim"));
  EXPECT_THAT(r.out, HasSubstr("--realtime"));
}

TEST(Cli, UsageErrorsExitWithTwo) {
  EXPECT_EQ(touchline_cli("").status, 2);
  EXPECT_EQ(touchline_cli("fly").status, 2);
  EXPECT_EQ(touchline_cli("run").status, 2);  // --board is required
  auto r = touchline_cli("run --board boards/sim.toml --duration -3");
  EXPECT_EQ(r.status, 2);
  r = touchline_cli("run --board no/such/board.toml");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("no/such/board.toml"));
  r = touchline_cli("run --board boards/sim.toml --sim nosuchdevice");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("--sim: error: the board has no device 'nosuchdevice'"));
}

TEST(Cli, CheckBoardNamesTheLineOfATypoAndSuggestsTheKey) {
  TempBoardDir dir;
  const std::string text = replaced(sim_board_text(), "noise_deg = 1.5", "nosie_deg = 1.5");
  const auto path = dir.write("typo.toml", text);
  const auto r = touchline_cli("check-board '" + path.string() + "'");
  EXPECT_EQ(r.status, 2);
  const int line = touchline::testing::line_of(text, "nosie_deg");
  EXPECT_THAT(r.err, HasSubstr(path.string() + ":" + std::to_string(line) +
                               ":1: error: unknown key 'nosie_deg' in [devices.compass] (did you mean 'noise_deg'?)"));
  EXPECT_THAT(r.err, HasSubstr("1 error in the board"));
  EXPECT_EQ(r.out, "");
}

TEST(Cli, CheckBoardPrintsTheResolvedBoard) {
  const auto r = touchline_cli("check-board boards/sim.toml");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("[devices.drive]  # wheel_drive\nbackend = \"sim\"\n"));
  EXPECT_THAT(r.out, HasSubstr("# boards/sim.toml: ok"));
}

TEST(Cli, RunWritesTheSummaryAndExitsWithZero) {
  TempBoardDir dir;
  const auto summary = dir.path() / "summary.json";
  const auto r = touchline_cli("run --board boards/sim.toml --duration 2 --seed 4 --summary '" + summary.string() + "'");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("localization  method fused"));
  EXPECT_THAT(r.out, HasSubstr("trace hash"));
  std::ifstream in(summary);
  const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_THAT(json, HasSubstr("\"seed\": 4"));
  EXPECT_THAT(json, HasSubstr("\"trace_hash\": \""));
}

TEST(Cli, AnOverrunWithPolicyStopExitsWithOne) {
  TempBoardDir dir;
  const auto path = dir.write("stop.toml", replaced(sim_board_text(), "motion       = { divisor = 4 }",
                                                    "motion       = { divisor = 4, inject_exec_us = 25000, overrun = \"stop\" }"));
  const auto summary = dir.path() / "s.json";
  const auto r = touchline_cli("run --quiet --board '" + path.string() + "' --summary '" + summary.string() + "'");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("touchline: stopped: task 'motion' overran its deadline (policy stop)"));
  std::ifstream in(summary);
  const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_THAT(json, HasSubstr("\"stopped_by_overrun\": true"));  // the summary is still written
}

TEST(Cli, AnUnwritableSummaryExitsWithOne) {
  const auto r = touchline_cli("run --quiet --board boards/sim.toml --duration 0.1 --summary /nonexistent/dir/s.json");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("cannot write the summary to /nonexistent/dir/s.json"));
}

TEST(Cli, RunDrawsThePlot) {
  TempBoardDir dir;
  const auto png = dir.path() / "run.png";
  const auto r = touchline_cli("run --board boards/sim.toml --duration 2 --plot '" + png.string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("plot written to " + png.string()));
  const auto decoded = touchline::testing::decode_png_file(png.string());
  ASSERT_EQ(decoded.error, "");
  EXPECT_EQ(decoded.width, 1200u);
  EXPECT_EQ(decoded.height, 800u);
}

TEST(Cli, AnUnwritablePlotExitsWithOneBeforeTheRun) {
  const auto r = touchline_cli("run --board boards/sim.toml --plot /nonexistent/dir/run.png");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("touchline: cannot write the plot to /nonexistent/dir/run.png"));
  EXPECT_EQ(r.out, "");  // the 60 s match was not played first
}

TEST(Cli, LatencyMeasuresWakeUps) {
  auto r = touchline_cli("latency --rate 500 --seconds 0.2 --json");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("\"rate_hz\": 500.000"));
  EXPECT_THAT(r.out, HasSubstr("\"wakeup_latency_us\": {\"p50\": "));
  r = touchline_cli("latency --rate 500 --seconds 0.1");
  EXPECT_EQ(r.status, 0);
  EXPECT_THAT(r.out, HasSubstr("wake-up latency over "));
  EXPECT_EQ(touchline_cli("latency --rate 0").status, 2);
  EXPECT_EQ(touchline_cli("latency --rt-priority 100").status, 2);
}

TEST(Cli, RunReportsTheExecutiveStatistics) {
  TempBoardDir dir;
  const auto summary = dir.path() / "s.json";
  const auto r = touchline_cli("run --quiet --board boards/sim.toml --duration 1 --summary '" + summary.string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  std::ifstream in(summary);
  const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* key : {"\"wakeup_latency_us\"", "\"p99\"", "\"slips\"", "\"exec_histogram\"", "\"skipped_releases\"",
                          "\"rate_hz\"", "\"thread\": \"own\"", "\"overrun_policy\": \"skip\"", "\"budget_utilization\""}) {
    EXPECT_THAT(json, HasSubstr(key));
  }
}

TEST(Cli, RenderWritesAPngOfTheCamerasView) {
  TempBoardDir dir;
  const auto out = dir.path() / "view.png";
  auto r = touchline_cli("render --board boards/sim.toml --at -0.6,-0.35,20 --tilt -15 --out '" + out.string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("320 x 240"));
  std::ifstream in(out, std::ios::binary);
  const std::string png((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(png.size(), 33u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(png.substr(12, 4), "IHDR");
  EXPECT_EQ(static_cast<unsigned char>(png[18]) * 256 + static_cast<unsigned char>(png[19]), 320);  // width
  EXPECT_EQ(static_cast<unsigned char>(png[22]) * 256 + static_cast<unsigned char>(png[23]), 240);  // height
  EXPECT_EQ(touchline_cli("render --board boards/sim.toml --at 1,2").status, 2);
  r = touchline_cli("render --board boards/sim.toml --at 0,0,0 --camera front_camera --out '" + out.string() + "'");
  EXPECT_EQ(r.status, 2);  // the board has no front camera
}

TEST(Cli, EverySampleBoardRuns) {
  for (const char* board : {"sim", "sim-avbsls", "sim-ersow", "sim-sauro", "sim-sanbot", "sim-ballblaster",
                            "sim-ballblaster-opponent"}) {
    const auto r = touchline_cli(std::string("run --quiet --duration 2 --board boards/") + board + ".toml");
    EXPECT_EQ(r.status, 0) << board << ": " << r.err;
  }
}

TEST(Cli, BackendsListsRolesAndParameters) {
  const auto r = touchline_cli("backends");
  EXPECT_EQ(r.status, 0);
  EXPECT_THAT(r.out, HasSubstr("[devices.drive]  wheel_drive, required"));
  EXPECT_THAT(r.out, HasSubstr("wheel_radius_m (number, required)"));
  EXPECT_THAT(r.out, HasSubstr("backend = \"sim\""));
}

TEST(Cli, DxlScanFindsTheEmulatedServosAndTracesThePackets) {
  auto r = touchline_cli("dxl scan --port emulator:AX-12A:1,AX-18A:4 --protocol 1 --last-id 5 --trace");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("ID   1  AX-12A       model    12  firmware  24  protocol 1.0  1000000 baud"));
  EXPECT_THAT(r.out, HasSubstr("ID   4  AX-18A       model    18"));
  EXPECT_THAT(r.err, HasSubstr("TX FF FF 01 02 01 FB\nRX FF FF 01 02 00 FC\n"));  // ping of ID 1 and its reply
  r = touchline_cli("dxl scan --port emulator:AX-12A:1 --last-id 3");  // both protocols: 1.0 finds it
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("ID   1  AX-12A"));
  r = touchline_cli("dxl scan --port emulator:AX-12A:1 --protocol 2 --last-id 3");
  EXPECT_EQ(r.status, 1);  // AX servos do not speak 2.0
  EXPECT_THAT(r.err, HasSubstr("no model 'AX-12A' in protocol 2.0"));
}

TEST(Cli, DxlReadAndWriteItemsByName) {
  auto r = touchline_cli("dxl write --port emulator:XL430-W250:3 --protocol 2 --id 3 --item goal_position --value 1.5");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("goal_position = 1.50"));
  EXPECT_THAT(r.out, HasSubstr("rad (raw 978)"));  // 1.5 rad in 4096 counts a turn
  r = touchline_cli("dxl read --port emulator:XL430-W250:3 --protocol 2 --id 3 --item model_number");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("model_number = 1060"));
  r = touchline_cli("dxl write --port emulator:AX-12A:1 --id 1 --item present_position --value 1");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("present_position is read-only"));
  r = touchline_cli("dxl read --port emulator:AX-12A:1 --id 1 --item goal_positon");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("did you mean 'goal_position'?"));
  r = touchline_cli("dxl read --port emulator:AX-12A:1 --id 9 --item goal_position");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("ID 9: no status packet for ping"));
  r = touchline_cli("dxl read --port /nonexistent/ttyUSB9 --id 1 --item goal_position");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("/nonexistent/ttyUSB9"));
}

TEST(Cli, DxlEmulateServesAPtyThatScanFinds) {
  TempBoardDir dir;
  const auto link = (dir.path() / "ttyDXL").string();
  const auto out = (dir.path() / "emulate.out").string();
  const std::string start = std::string("'") + TOUCHLINE_BINARY + "' dxl emulate --models AX-12A:1,AX-12A:2 --link '" +
                            link + "' --seconds 4 >'" + out + "' 2>&1 &";
  ASSERT_EQ(std::system(start.c_str()), 0);
  for (int i = 0; i < 100 && !std::filesystem::exists(link); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(std::filesystem::exists(link));
  // The emulator is another process: on a loaded machine (CI runs the kernel bench's QEMU
  // beside this) its reply can come well past a real bus's few milliseconds. This test is
  // about discovery, so it allows 200 ms.
  auto r = touchline_cli("dxl scan --port '" + link + "' --protocol 1 --last-id 4 --latency-us 200000");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("ID   1  AX-12A"));
  EXPECT_THAT(r.out, HasSubstr("ID   2  AX-12A"));
  EXPECT_TRUE(r.err.empty()) << r.err;  // a pty has no latency to warn about
  r = touchline_cli("dxl models");
  EXPECT_THAT(r.out, HasSubstr("XL430-W250   protocol 2.0  model number  1060"));
}

TEST(Cli, TheWebcamBoardIsValidAndSaysWhenTheCameraIsMissing) {
  auto r = touchline_cli("check-board boards/webcam.toml");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("backend = \"v4l2\""));
  if (!std::filesystem::exists("/dev/video0")) {  // the kernel bench runs it against vivid
    r = touchline_cli("run --quiet --duration 1 --board boards/webcam.toml");
    EXPECT_EQ(r.status, 1);
    EXPECT_THAT(r.err, HasSubstr("configuring head_camera: open /dev/video0: No such file or directory"));
  }
}

TEST(Cli, PidStepMeasuresTheSimulatedWheelAndWritesAPlot) {
  TempBoardDir dir;
  const auto plot = dir.path() / "step.svg";
  const auto csv = dir.path() / "step.csv";
  const auto r = touchline_cli("pid step --board boards/sim.toml --wheel left --speed 0.5 --plot '" + plot.string() +
                               "' --csv '" + csv.string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("wheel left, step to 0.500 m/s (20.000 rad/s), simulated, virtual time, loop at 200 Hz"));
  EXPECT_THAT(r.out, HasSubstr("rise time (10-90 %)"));
  EXPECT_THAT(r.out, HasSubstr("(goal < 10 %: met)"));
  EXPECT_THAT(r.out, HasSubstr("(goal < 2 %: met)"));
  std::ifstream svg(plot);
  const std::string text((std::istreambuf_iterator<char>(svg)), std::istreambuf_iterator<char>());
  EXPECT_THAT(text, HasSubstr("<svg"));
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n') > 10, true);
  EXPECT_NE(text.find("<polyline"), std::string::npos);
  // The CSV: a header and one row per loop step (0.1 s before, 1 s after, at 200 Hz).
  std::ifstream rows(csv);
  std::string line;
  std::getline(rows, line);
  EXPECT_EQ(line, "t_s,target_rad_s,speed_rad_s,duty");
  int n = 0;
  double last_speed = 0.0;
  while (std::getline(rows, line)) {
    ++n;
    last_speed = std::stod(line.substr(line.find(',', line.find(',') + 1) + 1));
  }
  EXPECT_EQ(n, 20 + 200 + 1);
  EXPECT_NEAR(last_speed, 20.0, 0.4);
  // The same seed, the same response.
  const auto again = touchline_cli("pid step --board boards/sim.toml --wheel left --speed 0.5 --plot '" +
                                   plot.string() + "'");
  EXPECT_EQ(again.out.substr(0, again.out.find("plot")), r.out.substr(0, r.out.find("plot")));
}

TEST(Cli, PidStepRefusesWhatItCannotTune) {
  auto r = touchline_cli("pid step --board boards/sim.toml --wheel middle");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("no wheel 'middle' on this drive; wheels are: left, right"));
  r = touchline_cli("pid step --board boards/sim.toml --speed 5");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("beyond the drive's max_wheel_speed_rad_s"));
  // A drive whose loops the world closes has no PID to tune.
  TempBoardDir dir;
  const auto board = dir.write("world.toml", replaced(sim_board_text(), "loop = \"pid\"", "loop = \"world\""));
  r = touchline_cli("pid step --board '" + board.string() + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("runs no software speed loop"));
}

TEST(Cli, APidDriveWithoutItsHardwareSaysWhichWheelAndChip) {
  TempBoardDir dir;
  std::string text = replaced(sim_board_text(), "backend = \"sim\"\nwheel_radius_m = 0.025",
                              "backend = \"pid\"\npwm_chip = 7\npwm_channels = [0, 1]\n"
                              "direction_chip = \"gpiochip0\"\ndirection_lines = [\"GPIO5\", \"GPIO6\"]\n"
                              "encoder_chip = \"gpiochip0\"\nencoder_a = [\"GPIO17\", \"GPIO22\"]\n"
                              "encoder_b = [\"GPIO18\", \"GPIO23\"]\nwheel_radius_m = 0.025");
  text = replaced(text, "loop = \"pid\"", "");
  const auto board = dir.write("pid.toml", text);
  auto r = touchline_cli("pid step --yes --board '" + board.string() + "'");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("wheel left: pwmchip7/pwm0: no PWM chip /sys/class/pwm/pwmchip7"));
  r = touchline_cli("run --duration 1 --board '" + board.string() + "'");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("drive: wheel left: pwmchip7/pwm0: no PWM chip"));
}

namespace {
// Whether this machine has any USB device (not a root hub): sysfs names them "B-P...".
bool machine_has_usb_devices() {
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/sys/bus/usb/devices", ec)) {
    const auto name = e.path().filename().string();
    if (name.find('-') != std::string::npos && name.find(':') == std::string::npos) return true;
  }
  return false;
}
}  // namespace

TEST(Cli, DevicesListsTheUsbDevicesAndChecksABoardAgainstThem) {
  auto r = touchline_cli("devices");
  EXPECT_EQ(r.status, 0) << r.err;
  if (machine_has_usb_devices()) {
    EXPECT_THAT(r.out, HasSubstr("connected:"));
  } else {
    EXPECT_EQ(r.out, "no USB devices connected (libusb lists none besides the root hubs)\n");
  }
  // A board whose compass is a USB device nobody plugged in: named, with the reason.
  TempBoardDir dir;
  const std::string usb_compass = replaced(sim_board_text(), "[devices.compass]\nbackend = \"sim\"\n",
                                           "[devices.compass]\nbackend = \"nmea\"\nport = \"usb:1209:0001:TL-NOPE\"\n"
                                           "[devices.compass.sim]\n");
  const auto board = dir.write("usb.toml", usb_compass);
  r = touchline_cli("devices --board '" + board.string() + "'");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.out, HasSubstr("[devices.compass] port = \"usb:1209:0001:TL-NOPE\": NOT SATISFIED: "
                               "no connected USB device is usb:1209:0001:TL-NOPE"));
  EXPECT_THAT(r.out, HasSubstr("1 board entry is not satisfied"));
  // A malformed name is a board error: file, line, what was expected.
  const auto bad = dir.write("bad.toml", replaced(usb_compass, "usb:1209:0001:TL-NOPE", "usb:1209"));
  r = touchline_cli("devices --board '" + bad.string() + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("bad.toml:"));
  EXPECT_THAT(r.err, HasSubstr("'port' in [devices.compass] is not a valid USB name: 'usb:1209': no product id after "
                               "the vendor id (expected usb:VVVV:PPPP[:SERIAL]"));
  // The hid backend's names are USB identities too.
  const auto hid = dir.write("hid.toml", replaced(sim_board_text(), "[devices.compass]\nbackend = \"sim\"\n",
                                                  "[devices.compass]\nbackend = \"hid\"\ndevice = \"hid:16c0:05df\"\n"
                                                  "layout = \"touchline\"\n[devices.compass.sim]\n"));
  r = touchline_cli("devices --board '" + hid.string() + "'");
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_THAT(r.out, HasSubstr("[devices.compass] device = \"hid:16c0:05df\": NOT SATISFIED: no connected USB device "
                               "is hid:16c0:05df (a HID device on another bus"));
  // The simulated board names no device: nothing to satisfy.
  r = touchline_cli("devices --board boards/sim.toml");
  EXPECT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("boards/sim.toml: 0 device entries"));
}

// A node a board names that is there but refused (the service's user lacks the group):
// `touchline devices` says so, with the node's mode and group and what fixes it. Root may
// open anything, so as root the command runs as nobody (setpriv, util-linux).
TEST(Cli, DevicesSaysWhenABoardsNodeIsThereButRefusedAndWhatFixesIt) {
  namespace fs = std::filesystem;
  const bool root = geteuid() == 0;
  const std::string as_user = root ? "setpriv --reuid=65534 --regid=65534 --clear-groups " : "";
  // Under /dev/shm, so that the board names a /dev path; readable by nobody.
  const fs::path dir = fs::path("/dev/shm") / ("touchline-test-" + std::to_string(getpid()));
  fs::create_directories(dir);
  fs::copy(fs::path(TOUCHLINE_SOURCE_DIR) / "boards" / "fields", dir / "fields");
  std::ifstream webcam(fs::path(TOUCHLINE_SOURCE_DIR) / "boards" / "webcam.toml");
  const std::string text((std::istreambuf_iterator<char>(webcam)), std::istreambuf_iterator<char>());
  const fs::path node = dir / "video0";
  std::ofstream(dir / "webcam.toml") << replaced(text, "device = \"/dev/video0\"", "device = \"" + node.string() + "\"");
  std::ofstream(node).put('\0');
  // As a camera is on Debian: group video may read and write it; nobody is not in it.
  const group* video = getgrnam("video");
  ASSERT_NE(video, nullptr);
  if (root) {
    ASSERT_EQ(chown(node.c_str(), 0, video->gr_gid), 0);
  }
  fs::permissions(node, root ? fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read | fs::perms::group_write
                             : fs::perms::none);
  fs::permissions(dir, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec | fs::perms::others_read |
                           fs::perms::others_exec);
  const std::string board = (dir / "webcam.toml").string();
  auto r = touchline_cli("devices --board '" + board + "'", as_user);
  EXPECT_EQ(r.status, 1) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("[devices.head_camera] device = \"" + node.string() + "\": NOT SATISFIED: " + node.string() +
                               " is there, but user " + (root ? "nobody" : "") ));
  EXPECT_THAT(r.out, HasSubstr("cannot read and write it (Permission denied)"));
  EXPECT_THAT(r.out, HasSubstr("60-touchline.rules"));
  if (root) {
    EXPECT_THAT(r.out, HasSubstr("-rw-rw---- root:video; add the user to group video (usermod -aG video USER"));
  }
  // Open to all, the same node satisfies the board.
  fs::permissions(node, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read | fs::perms::group_write |
                            fs::perms::others_read | fs::perms::others_write);
  r = touchline_cli("devices --board '" + board + "'", as_user);
  EXPECT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("device = \"" + node.string() + "\": ok"));
  std::error_code ec;
  fs::remove_all(dir, ec);
}

// The Raspberry Pi Ball Blaster: it validates anywhere; run here (no GPIO chips: CI and
// development machines), it stops at once, naming the chip and the line it looked for.
TEST(Cli, ThePiBallBlasterValidatesAndFailsToRunWithoutItsGpioChip) {
  auto r = touchline_cli("check-board boards/pi-ballblaster.toml");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("backend = \"gpiod\""));
  EXPECT_THAT(r.out, HasSubstr("meanings = [\"ball_held\", \"ball_held\", \"reverse_collision\", \"lift_off\"]"));
  if (std::filesystem::exists("/dev/gpiochip0")) GTEST_SKIP() << "this machine has /dev/gpiochip0";
  r = touchline_cli("run --board boards/pi-ballblaster.toml --duration 1");
  EXPECT_NE(r.status, 0);
  EXPECT_THAT(r.err, HasSubstr("configuring ball_sensors: channel ball_left: gpiochip0 line GPIO17: no such GPIO chip"));
}

// Each real device of the Pi Ball Blaster, run alone (every other device switched to its
// simulator), says which hardware it looked for when it is not there.
TEST(Cli, EachRealDeviceOfThePiBallBlasterNamesItsMissingHardware) {
  if (std::filesystem::exists("/dev/gpiochip0") || std::filesystem::exists("/sys/class/pwm/pwmchip0")) {
    GTEST_SKIP() << "this machine has GPIO or PWM hardware";
  }
  const std::vector<std::pair<std::string, std::string>> expected = {
      {"drive", "configuring drive: wheel left: pwmchip0/pwm0: no PWM chip /sys/class/pwm/pwmchip0"},
      {"ball_sensors", "configuring ball_sensors: channel ball_left: gpiochip0 line GPIO17: no such GPIO chip"},
      {"roller", "configuring roller: gpiochip0 line GPIO24: no such GPIO chip"},
      {"status_led", "configuring status_led: gpiochip0 line GPIO25: no such GPIO chip"},
      {"head_camera", "configuring head_camera: usb:046d:0825: no such USB device is plugged in"},
      {"pan_tilt", "configuring pan_tilt: usb:0403:6014: no such USB device is plugged in"},
      {"compass", "configuring compass: /dev/serial0: no such device"},
  };
  for (const auto& [device, message] : expected) {
    std::string sims;
    for (const auto& [other, unused] : expected) {
      if (other != device) sims += " --sim " + other;
    }
    const auto r = touchline_cli("run --quiet --duration 1 --board boards/pi-ballblaster.toml" + sims);
    EXPECT_EQ(r.status, 1) << device;
    EXPECT_THAT(r.err, HasSubstr(message)) << device;
  }
}

TEST(Cli, RunWithABadPathFileNamesItsLineAndExitsWithTwo) {
  TempBoardDir dir;
  const auto bad = dir.write("route.csv", "x, y, heading_deg, stop_s\n-0.5, -0.3\n0.4, -0.3, 90, -2\n9.0, 0.0\n");
  auto r = touchline_cli("run --quiet --duration 1 --board boards/sim.toml --path '" + bad.string() + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr(bad.string() + ":3:16: error: field 4 (stop_s): expected a stop time of 0 s or more, found '-2'"));
  EXPECT_THAT(r.err, HasSubstr(bad.string() + ":4:1: error: waypoint (9.0, 0.0) is outside the field 'ballblaster'"));
  EXPECT_THAT(r.err, HasSubstr("2 errors in the route file"));
  r = touchline_cli("run --quiet --duration 1 --board boards/sim.toml --path no/such/route.csv");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("no/such/route.csv: error: cannot read the route file: no such file"));
}

TEST(Cli, RunWithAPathFileDrivesItAndTheSummaryScoresTheStop) {
  TempBoardDir dir;
  const auto route = dir.write("route.csv", "-0.6, -0.35\n0.3, -0.35, 90, 2\n0.3, 0.3\n");
  const auto summary = dir.path() / "s.json";
  const auto r = touchline_cli("run --quiet --duration 10 --board boards/sim.toml --path '" + route.string() +
                               "' --summary '" + summary.string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  std::ifstream in(summary);
  const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_THAT(json, HasSubstr("\"source\": \"" + route.string() + "\""));
  EXPECT_THAT(json, HasSubstr("\"stops_measured\": 1"));
  EXPECT_THAT(json, HasSubstr("\"loop\": true"));  // sim.toml's [motion] loop, the default
  EXPECT_THAT(json, HasSubstr("\"mean_abs_dheading_deg\""));
}

// run --record, log info and replay (docs/log-format.md).
TEST(Cli, RecordThenReplayToTheSameTraceHash) {
  TempBoardDir dir;
  const auto log = (dir.path() / "sim.tlog").string();
  auto r = touchline_cli("run --quiet --duration 2 --board boards/sim.toml --record " + log);
  ASSERT_EQ(r.status, 0) << r.err;
  r = touchline_cli("log info " + log);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("board         sim (boards/sim.toml), seed 1, virtual time"));
  EXPECT_THAT(r.out, HasSubstr("2.000 s played (400 ticks of 5000 us)"));
  EXPECT_THAT(r.out, HasSubstr("head_camera    camera          sim"));
  EXPECT_THAT(r.out, HasSubstr("40 frames"));
  r = touchline_cli("replay " + log + " --summary " + (dir.path() / "replay.json").string());
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("replay        the same trace hash as the recorded run"));
  std::ifstream json(dir.path() / "replay.json");
  const std::string text(std::istreambuf_iterator<char>(json), {});
  EXPECT_THAT(text, HasSubstr("\"trace_hash_matches\": true"));
  EXPECT_THAT(text, HasSubstr("\"divergence\": null"));

  r = touchline_cli("replay boards/sim.toml");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("boards/sim.toml: not a touchline log: expected an SQLite 3 database"));
  r = touchline_cli("log info " + (dir.path() / "absent.tlog").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("absent.tlog: no such log file"));
}

// A device's error is in the log: a run whose compass could not be configured replays to
// the same failure, with no device.
TEST(Cli, AReplayFailsAsTheRecordedRunFailed) {
  if (std::filesystem::exists("/dev/serial0")) GTEST_SKIP() << "this machine has /dev/serial0";
  TempBoardDir dir;
  const auto log = (dir.path() / "pi.tlog").string();
  const std::string sims =
      " --sim drive --sim ball_sensors --sim roller --sim status_led --sim head_camera --sim pan_tilt";
  auto r = touchline_cli("run --quiet --duration 1 --board boards/pi-ballblaster.toml" + sims + " --record " + log);
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("configuring compass: /dev/serial0: no such device"));
  r = touchline_cli("replay --quiet " + log);
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("configuring compass: /dev/serial0: no such device"));
}

// The sim-avbsls board's calibration file is what `touchline calibrate avbsls` writes for its
// camera: regenerated here, byte for byte (the camera noise is seeded), so a change to the
// renderer, the pipeline or the procedure that moves the calibration shows up.
TEST(Cli, CalibrateAvbslsRewritesTheBoardsCalibrationFileExactly) {
  TempBoardDir dir;
  const auto out = dir.path() / "sim-avbsls.toml";
  auto r = touchline_cli("calibrate avbsls --board boards/sim-avbsls.toml --out '" + out.string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("least squares: theta_H 60."));  // the sim camera's 60 degree lens
  const auto slurp = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  const std::string committed = slurp(std::filesystem::path(TOUCHLINE_SOURCE_DIR) / "boards/calibration/sim-avbsls.toml");
  ASSERT_FALSE(committed.empty());
  EXPECT_EQ(slurp(out), committed) << "regenerate it: touchline calibrate avbsls --board boards/sim-avbsls.toml "
                                      "--out boards/calibration/sim-avbsls.toml";
  // A real camera cannot be calibrated by rendering: the error says so.
  r = touchline_cli("calibrate avbsls --board boards/webcam.toml --out '" + (dir.path() / "x.toml").string() + "'");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("head_camera is not simulated"));
}
