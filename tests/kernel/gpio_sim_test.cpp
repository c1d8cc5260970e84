// The GPIO lines and devices against the kernel's gpio-sim (built out of tree by
// build-gpio-sim, made by gpio_sim_chip.sh): real GPIO character devices of Debian's 6.1
// kernel, through libgpiod 1.6. Inputs are driven by writing pull-up / pull-down to the
// simulator's sysfs `pull`; outputs are read back from its `value`.
//
// Timing in QEMU is emulated: the waits are generous and the tests check order and
// counts, never durations.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <time.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "sysfs_text.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/robot.hpp"
#include "touchline/drivers/gpio.hpp"
#include "touchline/drivers/gpio_devices.hpp"
#include "touchline/drivers/monotonic_clock.hpp"

namespace {

using namespace std::chrono_literals;
using touchline::drivers::GpioBias;
using touchline::drivers::GpioEvent;
using touchline::drivers::GpioInput;
using touchline::drivers::GpioLineSpec;
using touchline::drivers::GpioOutput;
using touchline::hal::Timestamp;
using ::testing::HasSubstr;

constexpr const char* kLabel = "touchline-bench";
const std::string kConfig = "/sys/kernel/config/gpio-sim/bench";

using touchline::testing::read_line;
using touchline::testing::write_text;

struct SimChip {
  std::string dev = read_line(kConfig + "/dev_name");         // gpio-sim.0
  std::string chip = read_line(kConfig + "/bank0/chip_name");  // gpiochip0
  std::string line_dir(unsigned offset) const {
    return "/sys/devices/platform/" + dev + "/" + chip + "/sim_gpio" + std::to_string(offset);
  }
  void pull(unsigned offset, bool up) const { write_text(line_dir(offset) + "/pull", up ? "pull-up" : "pull-down"); }
  std::string value(unsigned offset) const { return read_line(line_dir(offset) + "/value"); }
};

Timestamp monotonic_now() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return Timestamp::from_ns(static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec);
}

// Reads events until `want` came or 5 s passed, polling the event fd.
std::vector<GpioEvent> wait_events(GpioInput& in, std::size_t want) {
  std::vector<GpioEvent> got;
  const auto give_up = std::chrono::steady_clock::now() + 5s;
  while (got.size() < want && std::chrono::steady_clock::now() < give_up) {
    pollfd p{in.event_fd(), POLLIN, 0};
    if (poll(&p, 1, 100) <= 0) continue;
    std::array<GpioEvent, 16> buf{};
    auto n = in.read_events(buf);
    if (!n) {
      ADD_FAILURE() << n.error().message();
      break;
    }
    got.insert(got.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(*n));
  }
  return got;
}

class GpioSim : public ::testing::Test {
 protected:
  void SetUp() override {
    for (unsigned i = 0; i < 8; ++i) sim.pull(i, false);  // every line starts low
  }
  SimChip sim;
};

TEST_F(GpioSim, RequestsByLabelByNameByPathAndByOffset) {
  auto by_label = GpioInput::open({kLabel, "BALL_R"});
  ASSERT_TRUE(by_label) << by_label.error().message();
  EXPECT_EQ(by_label->describe(), sim.chip + " line 1 (BALL_R)");
  auto by_path = GpioInput::open({"/dev/" + sim.chip, "3"});
  ASSERT_TRUE(by_path) << by_path.error().message();
  EXPECT_EQ(by_path->describe(), sim.chip + " line 3 (FLOOR)");
  // A udev-style link to the chip names the chip it points to.
  std::filesystem::remove("/tmp/gpio-header");
  std::filesystem::create_symlink("/dev/" + sim.chip, "/tmp/gpio-header");
  auto by_link = GpioInput::open({"/tmp/gpio-header", "SPARE"});
  ASSERT_TRUE(by_link) << by_link.error().message();
  EXPECT_EQ(by_link->describe(), sim.chip + " line 7 (SPARE)");
  auto unnamed = GpioInput::open({sim.chip, "6"});
  ASSERT_TRUE(unnamed) << unnamed.error().message();
  EXPECT_EQ(unnamed->describe(), sim.chip + " line 6");
}

TEST_F(GpioSim, WrongChipAndWrongLineSayWhatExists) {
  auto chip = GpioInput::open({"gpiochip7", "BALL_L"});
  ASSERT_FALSE(chip);
  EXPECT_EQ(chip.error().code(), touchline::hal::ErrorCode::disconnected);
  EXPECT_THAT(std::string(chip.error().message()), HasSubstr("gpiochip7 line BALL_L: no such GPIO chip"));
  EXPECT_THAT(std::string(chip.error().message()), HasSubstr("; chips are: " + sim.chip + " (touchline-bench)"));
  auto label = GpioInput::open({"touchline-bench2", "BALL_L"});
  ASSERT_FALSE(label);
  EXPECT_THAT(std::string(label.error().message()), HasSubstr("(did you mean 'touchline-bench'?)"));
  auto line = GpioInput::open({kLabel, "GPIO99"});
  ASSERT_FALSE(line);
  EXPECT_THAT(std::string(line.error().message()),
              HasSubstr(sim.chip + ": no line 'GPIO99' (touchline-bench, 8 lines); lines are: BALL_L, BALL_R, REAR"));
  auto typo = GpioInput::open({kLabel, "FLOR"});
  ASSERT_FALSE(typo);
  EXPECT_THAT(std::string(typo.error().message()), HasSubstr("did you mean 'FLOOR'?"));
  auto far = GpioInput::open({kLabel, "8"});
  ASSERT_FALSE(far);
  EXPECT_THAT(std::string(far.error().message()), HasSubstr("no line 8: touchline-bench has 8 lines"));
}

TEST_F(GpioSim, ABusyLineNamesItsHolder) {
  auto first = GpioInput::open({kLabel, "REAR", false, GpioBias::as_is, "rear-bumper"});
  ASSERT_TRUE(first) << first.error().message();
  auto second = GpioInput::open({kLabel, "REAR"});
  ASSERT_FALSE(second);
  EXPECT_THAT(std::string(second.error().message()), HasSubstr("busy: held by 'rear-bumper'"));
}

TEST_F(GpioSim, LevelsFollowThePullAndActiveLowInvertsThem) {
  auto high = GpioInput::open({kLabel, "BALL_L"});
  auto low = GpioInput::open({kLabel, "BALL_R", true});
  ASSERT_TRUE(high && low);
  EXPECT_FALSE(*high->level());
  EXPECT_TRUE(*low->level());  // low on the pin: active
  sim.pull(0, true);
  sim.pull(1, true);
  EXPECT_TRUE(*high->level());
  EXPECT_FALSE(*low->level());
}

TEST_F(GpioSim, TheRequestsBiasReachesTheLine) {
  // gpio-sim applies a requested bias as its pull: the kernel took the v1 bias flag.
  auto in = GpioInput::open({kLabel, "SPARE", false, GpioBias::pull_up});
  ASSERT_TRUE(in) << in.error().message();
  EXPECT_TRUE(*in->level());
  EXPECT_EQ(read_line(sim.line_dir(7) + "/pull"), "pull-up");
}

TEST_F(GpioSim, EdgesComeInOrderWithMonotonicTimestamps) {
  auto in = GpioInput::open({kLabel, "BALL_L"});
  ASSERT_TRUE(in);
  std::array<GpioEvent, 4> none{};
  EXPECT_EQ(*in->read_events(none), 0u);  // nothing waits, and it does not block
  // gpio-sim raises its interrupt through irq_work: pulls quicker than that merge into one
  // interrupt (as edges quicker than a real line's interrupt would), so each pull waits
  // for its event before the next, and the events are read together at the end.
  const Timestamp before = monotonic_now();
  for (const bool up : {true, false, true}) {
    sim.pull(0, up);
    pollfd p{in->event_fd(), POLLIN, 0};
    ASSERT_EQ(poll(&p, 1, 5000), 1) << "no event within 5 s";
    std::this_thread::sleep_for(20ms);
  }
  const auto ev = wait_events(*in, 3);
  const Timestamp after = monotonic_now();
  ASSERT_EQ(ev.size(), 3u);
  // The v1 uAPI reports the level read in its interrupt thread: the one pulled.
  EXPECT_TRUE(ev[0].active);
  EXPECT_FALSE(ev[1].active);
  EXPECT_TRUE(ev[2].active);
  EXPECT_GE(ev[0].stamp, before);  // CLOCK_MONOTONIC, as hal::Timestamp
  EXPECT_LT(ev[0].stamp, ev[1].stamp);
  EXPECT_LT(ev[1].stamp, ev[2].stamp);
  EXPECT_LE(ev[2].stamp, after);
}

TEST_F(GpioSim, ActiveLowEdgesAreLogical) {
  auto in = GpioInput::open({kLabel, "BALL_R", true});
  ASSERT_TRUE(in);
  sim.pull(1, true);  // high on the pin: inactive
  const auto ev = wait_events(*in, 1);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_FALSE(ev[0].active);
}

TEST_F(GpioSim, OutputsReadBackThroughTheSimulatorsValue) {
  auto roller = GpioOutput::open({kLabel, "ROLLER"}, false);
  ASSERT_TRUE(roller) << roller.error().message();
  EXPECT_EQ(sim.value(4), "0");
  ASSERT_TRUE(roller->set(true));
  EXPECT_EQ(sim.value(4), "1");
  EXPECT_TRUE(roller->commanded());
  auto led = GpioOutput::open({kLabel, "LED", true}, true);  // active-low, on
  ASSERT_TRUE(led);
  EXPECT_EQ(sim.value(5), "0");
  ASSERT_TRUE(led->set(false));
  EXPECT_EQ(sim.value(5), "1");
}

TEST_F(GpioSim, ADeviceDebouncesABurstIntoOneCleanEdge) {
  touchline::drivers::MonotonicClock clock;
  // A long hold: the emulated guest may stall between two writes of the burst.
  touchline::drivers::GpioDigitalInputs balls("ball_sensors", {{"ball_left", {kLabel, "BALL_L"}}}, 400ms, clock);
  ASSERT_TRUE(balls.configure());
  ASSERT_TRUE(balls.start());
  const Timestamp before = monotonic_now();
  // Up, down, up, down, up as fast as sysfs takes them: gpio-sim may merge some of them
  // into one interrupt, but whatever reaches the debouncer ends up.
  for (int i = 0; i < 5; ++i) sim.pull(0, i % 2 == 0);
  std::this_thread::sleep_for(1s);
  std::array<touchline::hal::DigitalEdge, 8> edges{};
  auto n = balls.read_edges(edges);
  ASSERT_TRUE(n) << n.error().message();
  ASSERT_EQ(*n, 1u);
  EXPECT_TRUE(edges[0].active);
  EXPECT_GE(edges[0].stamp, before);  // stamped at the burst's first raw edge
  EXPECT_LT(edges[0].stamp, before + 400ms);
  EXPECT_TRUE(balls.read(0)->active);
  EXPECT_EQ(*balls.read_edges(edges), 0u);
  EXPECT_EQ(balls.health().state, touchline::hal::HealthState::ok);
}

TEST_F(GpioSim, TheBallSensorDeviceSeesABallInAndOut) {
  // The Ball Blaster's detectors are active-low: idle high, low on the ball.
  for (unsigned i = 0; i < 4; ++i) sim.pull(i, true);
  touchline::drivers::MonotonicClock clock;
  touchline::drivers::GpioDigitalInputs balls(
      "ball_sensors",
      {{"ball_left", {kLabel, "BALL_L", true}}, {"ball_right", {kLabel, "BALL_R", true}},
       {"rear", {kLabel, "REAR", true}}, {"floor", {kLabel, "FLOOR", true}}},
      20ms, clock);
  ASSERT_TRUE(balls.configure());
  ASSERT_TRUE(balls.start());
  for (std::size_t ch = 0; ch < 4; ++ch) EXPECT_FALSE(balls.read(ch)->active) << ch;
  std::array<touchline::hal::DigitalEdge, 8> edges{};
  sim.pull(1, false);  // ball in, seen by the right detector
  std::this_thread::sleep_for(300ms);
  ASSERT_EQ(*balls.read_edges(edges), 1u);
  EXPECT_EQ(edges[0].channel, 1u);
  EXPECT_TRUE(edges[0].active);
  EXPECT_TRUE(balls.read(1)->active);
  EXPECT_FALSE(balls.read(0)->active);
  sim.pull(1, true);  // ball out
  std::this_thread::sleep_for(300ms);
  ASSERT_EQ(*balls.read_edges(edges), 1u);
  EXPECT_EQ(edges[0].channel, 1u);
  EXPECT_FALSE(edges[0].active);
  EXPECT_FALSE(balls.read(1)->active);
  EXPECT_EQ(balls.line_description(3), sim.chip + " line 3 (FLOOR)");
}

// The kernel keeps 16 events per line and drops newer ones: 17 pulls without a read end
// at "up" while the 16 events kept end at "down". The device reads the line's level too
// and takes it when the difference lasts over two reads.
TEST_F(GpioSim, TheLevelIsRightAfterTheKernelDroppedEvents) {
  touchline::drivers::MonotonicClock clock;
  touchline::drivers::GpioDigitalInputs balls("ball_sensors", {{"ball_left", {kLabel, "BALL_L"}}}, 0ms, clock);
  ASSERT_TRUE(balls.configure());
  ASSERT_TRUE(balls.start());
  for (int i = 0; i < 17; ++i) {
    sim.pull(0, i % 2 == 0);               // up, down, ..., up
    std::this_thread::sleep_for(20ms);     // one interrupt each (gpio-sim merges quicker pulls)
  }
  std::array<touchline::hal::DigitalEdge, 32> edges{};
  ASSERT_TRUE(balls.read_edges(edges));
  std::this_thread::sleep_for(20ms);
  ASSERT_TRUE(balls.read_edges(edges));
  EXPECT_TRUE(balls.read(0)->active);
  std::printf("events dropped by the kernel: the device resynced %llu time(s)\n",
              static_cast<unsigned long long>(balls.resyncs()));
  EXPECT_EQ(balls.resyncs(), 1u);  // the 16 kept end at "down"
}

// A whole robot on the real clock with the gpiod backends: ball sensors with their
// meanings and the roller on the simulated chip, the rest simulated. A helper thread
// plays the ball: in on the left detector (ball held: the roller turns on), out, then
// the floor detector (lift-off). The run's summary says how long each was seen.
TEST_F(GpioSim, ARobotPublishesBallHeldAndLiftOffFromTheirChannels) {
  for (unsigned i = 0; i < 4; ++i) sim.pull(i, true);
  std::ifstream sim_board(std::string(std::getenv("KBENCH_FILES")) + "/sim.toml");
  ASSERT_TRUE(sim_board) << "sim.toml missing from the guest's files";
  std::string text((std::istreambuf_iterator<char>(sim_board)), std::istreambuf_iterator<char>());
  const std::string old_balls = text.substr(text.find("[devices.ball_sensors]"),
                                            text.find("[devices.head_camera]") - text.find("[devices.ball_sensors]"));
  text.replace(text.find(old_balls), old_balls.size(),
               "[devices.ball_sensors]\nbackend = \"gpiod\"\n"
               "channels = [\"ball_left\", \"ball_right\", \"rear\", \"floor\"]\n"
               "meanings = [\"ball_held\", \"ball_held\", \"reverse_collision\", \"lift_off\"]\n"
               "chip = \"touchline-bench\"\nlines = [\"BALL_L\", \"BALL_R\", \"REAR\", \"FLOOR\"]\n"
               "active_low = true\ndebounce_us = 5000\n\n"
               "[devices.roller]\nbackend = \"gpiod\"\nchip = \"touchline-bench\"\nline = \"ROLLER\"\n\n");
  std::filesystem::create_directories("/tmp/boards/fields");
  std::filesystem::copy_file(std::string(std::getenv("KBENCH_FILES")) + "/ballblaster.toml",
                             "/tmp/boards/fields/ballblaster.toml", std::filesystem::copy_options::overwrite_existing);
  { std::ofstream("/tmp/boards/gpio.toml") << text; }
  const auto board = touchline::boards::load_board("/tmp/boards/gpio.toml");
  std::string roller_while_held = "?";
  std::thread ball([&] {
    std::this_thread::sleep_for(500ms);
    sim.pull(0, false);  // ball in on the left
    std::this_thread::sleep_for(700ms);
    roller_while_held = sim.value(4);
    sim.pull(0, true);  // ball out
    std::this_thread::sleep_for(300ms);
    sim.pull(3, false);  // lift-off
    std::this_thread::sleep_for(500ms);
    sim.pull(3, true);
  });
  touchline::boards::RunOptions options;
  options.duration_s = 3.0;
  const auto s = touchline::boards::run_robot(board, options);
  ball.join();
  EXPECT_EQ(s.time_mode, "real");
  EXPECT_EQ(roller_while_held, "1");  // ball held turned the roller on
  EXPECT_EQ(sim.value(4), "0");       // and the stopped robot turned it off
  EXPECT_GT(s.ball_held_s, 0.2);
  EXPECT_LT(s.ball_held_s, 2.0);
  EXPECT_GT(s.lift_off_s, 0.1);
  EXPECT_EQ(s.reverse_collision_s, 0.0);
  for (const auto& d : s.devices) {
    if (d.role == "ball_sensors" || d.role == "roller") {
      EXPECT_EQ(d.health, "ok") << d.role << ": " << d.last_error;
    }
  }
}

}  // namespace

namespace {

// Last in the file (GoogleTest runs a suite in order), since it takes the chip away: a
// chip that goes (gpio-sim's live set to 0, as a USB GPIO adapter unplugged) makes the
// kernel answer ENODEV on the lines still held, and the devices fail, naming the line.
TEST_F(GpioSim, WhenTheChipGoesTheDevicesFailNamingTheLine) {
  touchline::drivers::MonotonicClock clock;
  touchline::drivers::GpioDigitalInputs balls(
      "ball_sensors", {{"ball_left", {kLabel, "BALL_L"}}, {"ball_right", {kLabel, "BALL_R"}}}, 5ms, clock);
  touchline::drivers::GpioDigitalOutput roller("roller", {kLabel, "ROLLER"});
  ASSERT_TRUE(balls.configure());
  ASSERT_TRUE(balls.start());
  ASSERT_TRUE(roller.configure());
  ASSERT_TRUE(roller.start());
  ASSERT_TRUE(balls.read(0));
  write_text(kConfig + "/live", "0");
  auto left = balls.read(0);
  ASSERT_FALSE(left);
  EXPECT_EQ(left.error().code(), touchline::hal::ErrorCode::disconnected);
  EXPECT_THAT(std::string(left.error().message()), HasSubstr(sim.chip + " line 0 (BALL_L): reading events: No such device"));
  std::array<touchline::hal::DigitalEdge, 4> edges{};
  EXPECT_TRUE(balls.read_edges(edges));  // no edges, but the call itself does not fail
  EXPECT_EQ(balls.health().state, touchline::hal::HealthState::failed);
  ASSERT_TRUE(balls.health().last_error);
  EXPECT_THAT(std::string(balls.health().last_error->message()), HasSubstr("ball_sensors: " + sim.chip + " line 0 (BALL_L)"));
  auto w = roller.write(true);
  ASSERT_FALSE(w);
  EXPECT_THAT(std::string(w.error().message()), HasSubstr("roller: " + sim.chip + " line 4 (ROLLER): setting the level"));
  EXPECT_EQ(roller.health().state, touchline::hal::HealthState::failed);
}

}  // namespace
