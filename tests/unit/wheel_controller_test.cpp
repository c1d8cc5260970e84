// One wheel's speed loop (control::WheelController) and the drive that runs one per wheel
// (control::PidWheelDrive): against scripted motors and encoders for the fault paths, and
// against the simulated world's motor model (duty in, wheel rotation out) for the step
// response the issue asks for: overshoot under 10 %, steady error under 2 %, anti-windup.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>

#include "heap_counter.hpp"
#include "sim_fixtures.hpp"
#include "touchline/control/pid_wheel_drive.hpp"
#include "touchline/control/step_test.hpp"
#include "touchline/control/wheel_controller.hpp"
#include "touchline/executive/virtual_clock.hpp"
#include "touchline/mocks/sim_wheel_io.hpp"

namespace control = touchline::control;
namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
using touchline::executive::VirtualClock;

namespace {

struct ScriptedMotor final : hal::MotorOutput {
  double duty = 0.5;  // not zero, so that a stop shows
  bool opened = false;
  hal::Result<void> open() override {
    opened = true;
    return {};
  }
  void close() override { opened = false; }
  hal::Result<void> set_duty(double d) override {
    duty = d;
    return {};
  }
  std::string describe() const override { return "scripted motor"; }
};

struct ScriptedEncoder final : hal::WheelEncoder {
  std::int64_t counts = 0;
  bool fail = false;
  bool fail_open = false;
  hal::Result<void> open() override {
    if (fail_open) return hal::Error(hal::ErrorCode::invalid_argument, "encoder", "no line 'ENC_A' on gpiochip0");
    return {};
  }
  void close() override {}
  hal::Result<std::int64_t> count() override {
    if (fail) return hal::Error(hal::ErrorCode::io, "encoder", "read failed");
    return counts;
  }
  std::string describe() const override { return "scripted encoder"; }
};

control::PidGains gains(control::AntiWindup mode = control::AntiWindup::clamping) {
  control::PidGains g;
  g.kp = 0.05;
  g.ki = 0.4;
  g.kff = 1.0 / 40.0;  // the motor's free speed at full duty
  g.anti_windup = mode;
  return g;
}

// The world's motor: 40 rad/s free speed, 5 % deadband, 80 ms lag; encoders of 1000 counts.
mocks::SimWorldConfig motor_world() {
  auto c = touchline::testing::quiet_world();
  c.robot.motor_time_constant_s = 0.08;
  c.robot.motor_free_speed_rad_s = 40.0;
  c.robot.motor_deadband = 0.05;
  c.robot.wheels.max_wheel_speed_rad_s = 60.0;  // lets a test ask for more than the motor can do
  return c;
}

struct SimRig {
  VirtualClock clock;
  mocks::SimWorld world;
  std::unique_ptr<control::PidWheelDrive> drive;

  explicit SimRig(control::AntiWindup mode = control::AntiWindup::clamping) : world(motor_world()) {
    std::vector<control::PidWheel> wheels;
    const auto& g = world.config().robot.wheels;
    for (std::size_t i = 0; i < 2; ++i) {
      wheels.push_back({i == 0 ? "left" : "right", std::make_unique<mocks::SimMotor>(world, clock, i),
                        std::make_unique<mocks::SimWheelEncoder>(world, clock, i, g.counts_per_revolution)});
    }
    control::WheelControllerConfig wc;
    wc.gains = gains(mode);
    drive = std::make_unique<control::PidWheelDrive>("drive", clock, g, wc, std::move(wheels));
    touchline::testing::bring_up(*drive);
  }
};

}  // namespace

TEST(WheelController, MeasuresSpeedFromCountDifferencesAndCommandsTheMotor) {
  ScriptedMotor motor;
  ScriptedEncoder encoder;
  control::WheelControllerConfig c;
  c.gains = gains();
  c.counts_per_rev = 1000.0;
  c.speed_filter_s = 0.0;  // raw differences, to check the arithmetic
  control::WheelController wheel(c, motor, encoder);
  wheel.set_target(10.0);
  ASSERT_TRUE(wheel.update(hal::Timestamp::from_seconds(0.0)).ok());
  EXPECT_EQ(motor.duty, 0.0);  // the first step only latches the count
  encoder.counts = 8;          // 8 counts in 5 ms: 8/1000 rev / 0.005 s
  ASSERT_TRUE(wheel.update(hal::Timestamp::from_seconds(0.005)).ok());
  EXPECT_NEAR(wheel.measured_rad_s(), 8.0 / 1000.0 * 2.0 * std::numbers::pi / 0.005, 1e-9);
  EXPECT_GT(motor.duty, 0.0);
  EXPECT_EQ(motor.duty, wheel.duty());
}

TEST(WheelController, AnEncoderFaultStopsTheMotor) {
  ScriptedMotor motor;
  ScriptedEncoder encoder;
  control::WheelControllerConfig c;
  c.gains = gains();
  c.counts_per_rev = 1000.0;
  control::WheelController wheel(c, motor, encoder);
  wheel.set_target(10.0);
  ASSERT_TRUE(wheel.update(hal::Timestamp::from_seconds(0.0)).ok());
  ASSERT_TRUE(wheel.update(hal::Timestamp::from_seconds(0.005)).ok());
  ASSERT_GT(motor.duty, 0.0);
  encoder.fail = true;
  const auto r = wheel.update(hal::Timestamp::from_seconds(0.010));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code(), hal::ErrorCode::io);
  EXPECT_EQ(motor.duty, 0.0);
}

TEST(WheelController, RefusesABadConfiguration) {
  ScriptedMotor motor;
  ScriptedEncoder encoder;
  control::WheelControllerConfig c;
  EXPECT_THROW(control::WheelController(c, motor, encoder), std::invalid_argument);  // no counts per rev
}

TEST(PidWheelDrive, AFaultOfOneWheelStopsBothAndNamesTheWheel) {
  VirtualClock clock;
  auto* left_motor = new ScriptedMotor;
  auto* right_motor = new ScriptedMotor;
  auto* right_encoder = new ScriptedEncoder;
  std::vector<control::PidWheel> wheels;
  wheels.push_back({"left", std::unique_ptr<hal::MotorOutput>(left_motor), std::make_unique<ScriptedEncoder>()});
  wheels.push_back({"right", std::unique_ptr<hal::MotorOutput>(right_motor),
                    std::unique_ptr<hal::WheelEncoder>(right_encoder)});
  control::WheelControllerConfig wc;
  wc.gains = gains();
  control::PidWheelDrive drive("drive", clock, touchline::testing::small_differential_drive(), wc, std::move(wheels));
  touchline::testing::bring_up(drive);
  EXPECT_TRUE(left_motor->opened);
  hal::WheelSpeeds s;
  s.rad_s = {5.0, 5.0};
  ASSERT_TRUE(drive.set_wheel_speeds(s).ok());
  ASSERT_TRUE(drive.run_loops(clock.now()).ok());
  clock.sleep_until(clock.now() + std::chrono::milliseconds(5));
  ASSERT_TRUE(drive.run_loops(clock.now()).ok());
  ASSERT_GT(left_motor->duty, 0.0);
  right_encoder->fail = true;
  clock.sleep_until(clock.now() + std::chrono::milliseconds(5));
  const auto r = drive.run_loops(clock.now());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(left_motor->duty, 0.0);
  EXPECT_EQ(right_motor->duty, 0.0);
  EXPECT_NE(std::string(r.error().message()).find("wheel right"), std::string::npos) << r.error().message();
  ASSERT_TRUE(drive.health().last_error.has_value());
  EXPECT_NE(drive.health().counters.errors, 0u);
  // Speeds beyond the limit are refused, naming the wheel.
  s.rad_s = {50.0, 0.0};
  const auto refused = drive.set_wheel_speeds(s);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(std::string(refused.error().message()).find("wheel left"), std::string::npos);
  EXPECT_TRUE(drive.stop().ok());
}

TEST(PidWheelDrive, ConfigureFailsWithTheWheelAndTheCause) {
  VirtualClock clock;
  auto bad = std::make_unique<ScriptedEncoder>();
  bad->fail_open = true;
  std::vector<control::PidWheel> wheels;
  wheels.push_back({"left", std::make_unique<ScriptedMotor>(), std::make_unique<ScriptedEncoder>()});
  wheels.push_back({"right", std::make_unique<ScriptedMotor>(), std::move(bad)});
  control::WheelControllerConfig wc;
  wc.gains = gains();
  control::PidWheelDrive drive("drive", clock, touchline::testing::small_differential_drive(), wc, std::move(wheels));
  const auto r = drive.configure();
  ASSERT_FALSE(r.ok());
  const std::string m(r.error().message());
  EXPECT_NE(m.find("wheel right"), std::string::npos) << m;
  EXPECT_NE(m.find("ENC_A"), std::string::npos) << m;
}

TEST(PidWheelDrive, StepResponseInTheSimulatedWorldMeetsTheSpec) {
  SimRig rig;
  control::StepTestConfig c;
  c.wheel = 0;
  c.setpoint_rad_s = 20.0;  // 0.5 m/s on a 2.5 cm wheel
  c.duration_s = 1.5;
  const auto trace = control::run_step_test(*rig.drive, rig.clock, c);
  ASSERT_TRUE(trace.ok()) << trace.error().message();
  const auto& m = trace->metrics;
  EXPECT_GT(m.rise_time_s, 0.0);
  EXPECT_LT(m.rise_time_s, 0.15);  // the motor alone, at the duty for 20 rad/s: 2.2 tau = 0.18 s
  EXPECT_LT(m.overshoot_fraction, 0.10);
  EXPECT_LT(m.steady_state_error_fraction, 0.02);
  EXPECT_GT(m.settling_time_s, 0.0);
  EXPECT_LT(m.settling_time_s, 0.6);
  // The truth agrees with what the loop measured: the world's wheel is at the set point.
  EXPECT_NEAR(rig.world.state_at(rig.clock.now()).wheel_speed_rad_s[0], 20.0, 0.5);
  // The other wheel was asked for nothing and did nothing.
  EXPECT_NEAR(rig.world.state_at(rig.clock.now()).wheel_speed_rad_s[1], 0.0, 1e-9);
}

TEST(PidWheelDrive, AntiWindupRecoversFromSaturationWhereAPlainIntegratorDoesNot) {
  // 55 rad/s for a second (the motor tops out at 40), then 20: how long until within 5 %.
  auto recovery_s = [](control::AntiWindup mode) {
    SimRig rig(mode);
    control::StepTestConfig c;
    c.setpoint_rad_s = 55.0;
    c.before_s = 0.0;
    c.duration_s = 1.0;
    const auto high = control::run_step_test(*rig.drive, rig.clock, c);
    EXPECT_TRUE(high.ok());
    EXPECT_EQ(high->peak_duty, 1.0);  // it did saturate
    c.setpoint_rad_s = 20.0;
    c.duration_s = 3.0;
    // No rest between: the step test starts the wheel from where it is.
    const auto low = control::run_step_test(*rig.drive, rig.clock, c);
    EXPECT_TRUE(low.ok());
    for (std::size_t i = 0; i < low->t_s.size(); ++i) {
      if (std::abs(low->speed_rad_s[i] - 20.0) < 1.0) return low->t_s[i];
    }
    return 1e9;
  };
  const double none = recovery_s(control::AntiWindup::none);
  const double clamped = recovery_s(control::AntiWindup::clamping);
  const double back = recovery_s(control::AntiWindup::back_calculation);
  EXPECT_LT(clamped, 0.3);
  EXPECT_LT(back, 0.3);
  EXPECT_GT(none, 3.0 * clamped);
}

TEST(PidWheelDrive, RunningTheLoopsAllocatesNothing) {
  SimRig rig;
  hal::WheelSpeeds s;
  s.rad_s = {10.0, -10.0};
  ASSERT_TRUE(rig.drive->set_wheel_speeds(s).ok());
  ASSERT_TRUE(rig.drive->run_loops(rig.clock.now()).ok());
  const auto before = touchline::testing::heap_allocations();
  for (int i = 0; i < 200; ++i) {
    rig.clock.sleep_until(rig.clock.now() + std::chrono::milliseconds(5));
    ASSERT_TRUE(rig.drive->run_loops(rig.clock.now()).ok());
    ASSERT_TRUE(rig.drive->read_encoders().ok());
  }
  EXPECT_EQ(touchline::testing::heap_allocations(), before);
  EXPECT_GT(rig.drive->read_encoders()->counts[0], 0);
  EXPECT_LT(rig.drive->read_encoders()->counts[1], 0);
}
