#pragma once
// A wheel drive whose speed loops run in software: one WheelController per wheel, each
// with its own motor output and encoder (a PWM H-bridge and a quadrature encoder on a
// robot, the simulated motor in tests). The robot calls run_loops() every tick of its
// `wheels` task; set_wheel_speeds() only moves the set points.
//
// A fault of any wheel's motor or encoder stops every wheel: a differential robot with
// one wheel running turns on the spot, which is worse than stopping. The fault is in the
// drive's health, naming the wheel.

#include <memory>
#include <string>
#include <vector>

#include "touchline/control/wheel_controller.hpp"
#include "touchline/hal/clock.hpp"
#include "touchline/hal/wheel_drive.hpp"

namespace touchline::control {

struct PidWheel {
  std::string name;  // "left", "right", "wheel0", ...: for messages and `touchline pid step`
  std::unique_ptr<MotorOutput> motor;
  std::unique_ptr<WheelEncoder> encoder;
};

class PidWheelDrive final : public hal::WheelDrive {
 public:
  // Throws std::invalid_argument when the wheels do not match the geometry's count.
  PidWheelDrive(std::string name, const hal::Clock& clock, hal::WheelGeometry geometry,
                WheelControllerConfig wheel_config, std::vector<PidWheel> wheels);
  ~PidWheelDrive() override;

  const hal::WheelGeometry& geometry() const override { return geometry_; }
  hal::Result<void> set_wheel_speeds(const hal::WheelSpeeds& speeds) override;
  hal::Result<hal::EncoderSample> read_encoders() override;
  bool runs_loops() const override { return true; }
  hal::Result<void> run_loops(hal::Timestamp now) override;

  std::size_t wheel_count() const { return wheels_.size(); }
  const std::string& wheel_name(std::size_t i) const { return wheels_[i].name; }
  const WheelController& controller(std::size_t i) const { return *controllers_[i]; }

 protected:
  hal::Result<hal::ConfigureReport> on_configure() override;
  hal::Result<void> on_start() override;
  hal::Result<void> on_stop() override;

 private:
  void stop_all();
  hal::Error wheel_error(const PidWheel& w, const hal::Error& e) const;
  void close_all();

  const hal::Clock& clock_;
  hal::WheelGeometry geometry_;
  std::vector<PidWheel> wheels_;
  std::vector<std::unique_ptr<WheelController>> controllers_;
  std::array<std::int64_t, hal::kMaxWheels> zero_{};
  bool open_ = false;
};

}  // namespace touchline::control
