// Each configured fault shows through the HAL as the real fault would: error codes,
// health, stale stamps, counts; and the devices' random streams are independent.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "sim_fixtures.hpp"
#include "touchline/executive/virtual_clock.hpp"
#include "touchline/mocks/sim_ball_sensors.hpp"
#include "touchline/mocks/sim_camera.hpp"
#include "touchline/mocks/sim_compass.hpp"
#include "touchline/mocks/sim_drive.hpp"
#include "touchline/mocks/fault_window.hpp"
#include "touchline/mocks/sim_pan_tilt.hpp"
#include "touchline/mocks/sim_range_sensor.hpp"

namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
using touchline::testing::bring_up;
using namespace std::chrono_literals;
using touchline::executive::VirtualClock;

namespace {
mocks::SimWorldConfig world_config() {
  auto c = touchline::testing::quiet_world(10.0, 10.0);
  c.ball.start_m = {4.0, 4.0};  // out of the way
  return c;
}
hal::Timestamp at(double s) { return hal::Timestamp::from_seconds(s); }

mocks::SimCameraConfig small_camera() {
  mocks::SimCameraConfig c;
  c.format = {32, 24, hal::PixelFormat::grey, 10.0};
  c.intrinsics = hal::CameraIntrinsics::from_fov(32, 24, 1.0);
  c.on_head = false;
  c.noise_std = 0.0;
  return c;
}

}  // namespace

// A repeating fault (fault_*_every_s): once in each period, whole, at a time its seed
// draws; the same seed the same times, another seed others; and a function of time alone.
TEST(FaultWindow, ARepeatingFaultComesOnceInEachPeriodAtItsSeedsTimes) {
  const mocks::FaultWindow w{10.0, 2.0, 60.0, mocks::fault_seed(7, "compass", "freeze")};
  ASSERT_TRUE(w.repeats());
  EXPECT_FALSE(w.active_at(9.99));
  EXPECT_EQ(w.started_by(9.99), 0u);
  double sum = 0.0;
  for (std::uint64_t n = 0; n < 50; ++n) {
    const double from = w.start_of(n);
    const double period = 10.0 + 60.0 * static_cast<double>(n);
    EXPECT_GE(from, period);
    EXPECT_LE(from + 2.0, period + 60.0);  // whole inside its period
    EXPECT_FALSE(w.active_at(from - 1e-6));
    EXPECT_TRUE(w.active_at(from));
    EXPECT_TRUE(w.active_at(from + 1.999));
    EXPECT_FALSE(w.active_at(from + 2.0));
    EXPECT_EQ(w.started_by(from - 1e-6), n);
    EXPECT_EQ(w.started_by(from), n + 1);
    EXPECT_EQ(w.started_by(period + 59.999), n + 1);
    sum += (from - period) / 58.0;
  }
  EXPECT_NEAR(sum / 50.0, 0.5, 0.15);  // spread over the period, not at one place in it
  // Active for 2 s in every 60: sampled each 10 ms over the 50 periods.
  int active = 0;
  for (int i = 0; i < 300000; ++i) active += w.active_at(10.0 + i * 0.01) ? 1 : 0;
  EXPECT_NEAR(active, 50 * 200, 50);
  const mocks::FaultWindow same{10.0, 2.0, 60.0, mocks::fault_seed(7, "compass", "freeze")};
  const mocks::FaultWindow other_seed{10.0, 2.0, 60.0, mocks::fault_seed(8, "compass", "freeze")};
  const mocks::FaultWindow other_fault{10.0, 2.0, 60.0, mocks::fault_seed(7, "compass", "stall")};
  EXPECT_EQ(same.start_of(3), w.start_of(3));
  EXPECT_NE(other_seed.start_of(3), w.start_of(3));
  EXPECT_NE(other_fault.start_of(3), w.start_of(3));
  // Without a period, the one window of fault_*_at_s and _for_s.
  const mocks::FaultWindow once{10.0, 2.0};
  EXPECT_FALSE(once.repeats());
  EXPECT_TRUE(once.active_at(11.0));
  EXPECT_FALSE(once.active_at(71.0));
  EXPECT_EQ(once.started_by(1000.0), 1u);
}

TEST(SimFaults, ACameraThatDisappearsFailsThenRecovers) {
  VirtualClock clock;
  mocks::SimWorld world(world_config());
  auto c = small_camera();
  c.disconnect = {1.0, 0.5};
  mocks::SimCamera cam("head_camera", world, clock, {}, c);
  bring_up(cam);
  for (int i = 1; i <= 30; ++i) {  // 0.1 s to 3.0 s
    clock.sleep_until(at(i * 0.1));
    auto f = cam.acquire(10ms);
    if (clock.now() >= at(1.0) && clock.now() < at(1.5)) {
      ASSERT_FALSE(f.ok()) << i;
      EXPECT_EQ(f.error().code(), hal::ErrorCode::disconnected);
      EXPECT_EQ(cam.health().state, hal::HealthState::failed);
    } else {
      ASSERT_TRUE(f.ok()) << i;
      cam.release(*f);
    }
  }
  EXPECT_EQ(cam.health().state, hal::HealthState::ok);  // ten good frames since it came back
  EXPECT_EQ(cam.health().counters.errors, 5u);
  EXPECT_EQ(cam.health().last_error->message(), "head_camera: the camera is gone (ENODEV)");
}

TEST(SimFaults, AStallingCameraTimesOut) {
  VirtualClock clock;
  mocks::SimWorld world(world_config());
  auto c = small_camera();
  c.stall = {0.5, 0.3};
  mocks::SimCamera cam("head_camera", world, clock, {}, c);
  bring_up(cam);
  clock.sleep_until(at(0.6));
  auto f = cam.acquire(10ms);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.error().code(), hal::ErrorCode::timeout);
  EXPECT_EQ(cam.health().counters.timeouts, 1u);
  clock.sleep_until(at(0.9));
  EXPECT_TRUE(cam.acquire(10ms).ok());
}

TEST(SimFaults, LostFramesShowAsGapsInTheSequence) {
  VirtualClock clock;
  mocks::SimWorld world(world_config());
  auto c = small_camera();
  c.drop_rate = 0.3;
  mocks::SimCamera cam("head_camera", world, clock, {}, c);
  bring_up(cam);
  int got = 0;
  for (int i = 1; i <= 1000; ++i) {
    clock.sleep_until(at(i * 0.1));
    if (auto f = cam.acquire(10ms)) {
      ++got;
      cam.release(*f);
    }
  }
  // A lost frame leaves the one before it, already taken: no frame that tick, and over
  // the run about 30 % of the frames are missing.
  EXPECT_NEAR(static_cast<double>(got) / 1000.0, 0.7, 0.05);
  EXPECT_NEAR(static_cast<double>(cam.dropped_frames()) / 1000.0, 0.3, 0.05);
}

TEST(SimFaults, AFrozenCompassRepeatsItsLastSampleThenTimesOut) {
  VirtualClock clock;
  mocks::SimWorld world(world_config());
  mocks::SimCompassConfig cc;
  cc.rate_hz = 10.0;
  cc.freeze = {1.0, 1.0};
  mocks::SimCompass compass("compass", world, clock, cc);
  bring_up(compass);
  clock.sleep_until(at(0.95));
  const auto before = compass.read()->stamp;
  clock.sleep_until(at(1.3));
  EXPECT_EQ(compass.read()->stamp, before);  // stale: its age grows, as a frozen sensor's does
  // Older than stale_after_s (0.5 s): no heading, as the NMEA and HID drivers say it.
  clock.sleep_until(at(1.5));
  const auto r = compass.read();
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code(), hal::ErrorCode::timeout);
  EXPECT_EQ(r.error().message(), "compass: no heading for 600 ms");
  EXPECT_EQ(compass.health().state, hal::HealthState::degraded);
  clock.sleep_until(at(2.05));
  EXPECT_EQ(compass.read()->stamp, at(2.0));
}

TEST(SimFaults, CompassDriftAndMotorDisturbance) {
  VirtualClock clock;
  mocks::SimWorld world(world_config());
  mocks::SimCompassConfig cc;
  cc.rate_hz = 10.0;
  cc.drift_rad_per_s = 0.01;
  cc.motor_disturbance_rad = 0.1;
  cc.max_wheel_speed_rad_s = 20.0;
  mocks::SimCompass compass("compass", world, clock, cc);
  bring_up(compass);
  clock.sleep_until(at(10.0));
  EXPECT_NEAR(compass.read()->heading_rad, 0.1, 1e-9);  // 10 s of drift, motors still
  world.command_wheel_speeds(world.time(), -10.0, 10.0);  // half speed, turning on the spot
  clock.sleep_until(at(11.0));
  const double truth = world.state_at(at(11.0)).pose.theta_rad;
  EXPECT_NEAR(hal::wrap_angle(compass.read()->heading_rad - truth), 0.11 + 0.05, 1e-6);
}

TEST(SimFaults, AnEncoderThatMissesCounts) {
  VirtualClock clock;
  mocks::SimWorld world(world_config());
  mocks::SimDrive drive("drive", world, clock, touchline::testing::small_differential_drive(), 0.1);
  bring_up(drive);
  hal::WheelSpeeds s;
  s.rad_s = {10.0, 10.0, 0, 0};
  ASSERT_TRUE(drive.set_wheel_speeds(s).ok());
  for (int i = 1; i <= 100; ++i) {
    clock.sleep_until(at(i * 0.01));
    ASSERT_TRUE(drive.read_encoders().ok());
  }
  const auto e = drive.read_encoders();
  const double truth = 10.0 * 1000.0 / (2 * std::numbers::pi);  // counts in 1 s
  EXPECT_NEAR(static_cast<double>(e->counts[0]) / truth, 0.9, 0.03);
  EXPECT_LT(e->counts[0], static_cast<std::int64_t>(truth));
}

TEST(SimFaults, ABouncingIrLineChatters) {
  VirtualClock clock;
  mocks::SimWorld world(world_config());
  mocks::SimBallSensors balls("ball_sensors", world, clock, {{"ball_left", 0.1, 0.0, 0.05}, {"ball_right", 0.1, 0.0, 0.05}});
  balls.set_bounce({1.0, 0.1}, 5ms);
  bring_up(balls);
  std::array<hal::DigitalEdge, 64> edges{};
  std::size_t left = 0, right = 0;
  bool on_the_grid = true;
  for (int i = 1; i <= 30; ++i) {  // polled every 10 ms, slower than the 5 ms bounce
    clock.sleep_until(at(0.9 + i * 0.01));
    auto n = balls.read_edges(edges);
    for (std::size_t k = 0; k < *n; ++k) {
      (edges[k].channel == 0 ? left : right)++;
      if (edges[k].channel == 0 && edges[k].stamp < at(1.1)) on_the_grid &= edges[k].stamp.ns % 5'000'000 == 0;
    }
  }
  // 100 ms of a 5 ms toggle: about 20 edges, each at its own time, though read half as often.
  EXPECT_GE(left, 18u);
  EXPECT_LE(left, 22u);
  EXPECT_TRUE(on_the_grid);
  EXPECT_EQ(right, 0u);
}

TEST(SimFaults, ASilentOrOverloadedHead) {
  VirtualClock clock;
  mocks::SimWorld world(world_config());
  mocks::SimPanTilt head("pan_tilt", world, clock, {-1.5, 1.5, -0.5, 0.5, 2.0}, 0.0);
  head.set_faults({1.0, 0.5}, {2.0, 0.5});
  bring_up(head);
  clock.sleep_until(at(1.2));
  auto r = head.read_state(2ms);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code(), hal::ErrorCode::timeout);
  EXPECT_EQ(r.error().message(), "pan_tilt: no status packet from the servos");
  EXPECT_EQ(head.health().state, hal::HealthState::degraded);
  clock.sleep_until(at(1.9));
  ASSERT_TRUE(head.command({1.0, 0.0, 0.5}).ok());
  clock.sleep_until(at(2.1));
  auto o = head.command({-1.0, 0.0, 0.0});
  ASSERT_FALSE(o.ok());
  EXPECT_EQ(o.error().code(), hal::ErrorCode::device_fault);
  EXPECT_EQ(head.health().state, hal::HealthState::failed);
  const double stopped = world.current().head_pan_rad;
  world.advance_to(at(2.4));
  EXPECT_DOUBLE_EQ(world.current().head_pan_rad, stopped);  // torque off: it stays
}

TEST(SimFaults, NoiseDoesNotDependOnHowOftenADeviceIsRead) {
  // The compass read every sample or every fifth; the encoders every 10 ms or once.
  auto headings = [](int every) {
    VirtualClock clock;
    mocks::SimWorld world(world_config());
    mocks::SimCompass compass("compass", world, clock, {.noise_std_rad = 0.05, .rate_hz = 10.0});
    EXPECT_TRUE(compass.configure().ok() && compass.start().ok());
    std::vector<double> at_multiples_of_five;
    for (int i = 1; i <= 40; ++i) {
      clock.sleep_until(at(i * 0.1));
      if (i % every != 0) continue;
      const double h = compass.read()->heading_rad;
      if (i % 5 == 0) at_multiples_of_five.push_back(h);
    }
    return at_multiples_of_five;
  };
  EXPECT_EQ(headings(1), headings(5));
  auto counts = [](bool often) {
    VirtualClock clock;
    mocks::SimWorld world(world_config());
    mocks::SimDrive drive("drive", world, clock, touchline::testing::small_differential_drive(), 0.2);
    EXPECT_TRUE(drive.configure().ok() && drive.start().ok());
    hal::WheelSpeeds s;
    s.rad_s = {10.0, -7.0, 0, 0};
    EXPECT_TRUE(drive.set_wheel_speeds(s).ok());
    if (often) {
      for (int i = 1; i < 100; ++i) {
        clock.sleep_until(at(i * 0.01));
        (void)drive.read_encoders();
      }
    }
    clock.sleep_until(at(1.0));
    return drive.read_encoders()->counts;
  };
  EXPECT_EQ(counts(true), counts(false));
}

TEST(SimFaults, AddingADeviceDoesNotChangeAnothersNoise) {
  auto headings = [](bool with_sonar) {
    VirtualClock clock;
    mocks::SimWorld world(world_config());
    // The sonar, when there is one, is made and started first and read before the compass.
    std::unique_ptr<mocks::SimRangeSensor> sonar;
    if (with_sonar) {
      sonar = std::make_unique<mocks::SimRangeSensor>("sonar", world, clock,
                                                      mocks::SimRangeSensorConfig{0.0, 0.0, {0.03, 3.0, 0.5}, 0.02});
      EXPECT_TRUE(sonar->configure().ok() && sonar->start().ok());
    }
    mocks::SimCompass compass("compass", world, clock, {.noise_std_rad = 0.05, .rate_hz = 10.0});
    EXPECT_TRUE(compass.configure().ok() && compass.start().ok());
    std::vector<double> out;
    for (int i = 1; i <= 20; ++i) {
      clock.sleep_until(at(i * 0.1));
      if (sonar) (void)sonar->read();
      out.push_back(compass.read()->heading_rad);
    }
    return out;
  };
  EXPECT_EQ(headings(false), headings(true));
}
