#pragma once
// One wheel's motor and encoder in the simulated world, for the software speed loops of
// control::PidWheelDrive (the `sim_pid` drive backend): the motor takes a duty, as an
// H-bridge would, and the encoder counts the wheel's true rotation, quantised.

#include <cstddef>

#include "touchline/hal/motor.hpp"
#include "touchline/hal/clock.hpp"
#include "touchline/mocks/sim_world.hpp"

namespace touchline::mocks {

class SimMotor final : public hal::MotorOutput {
 public:
  SimMotor(SimWorld& world, const hal::Clock& clock, std::size_t wheel) : world_(world), clock_(clock), wheel_(wheel) {}
  hal::Result<void> open() override;
  void close() override;
  hal::Result<void> set_duty(double duty) override;
  std::string describe() const override;

 private:
  SimWorld& world_;
  const hal::Clock& clock_;
  std::size_t wheel_;
};

class SimWheelEncoder final : public hal::WheelEncoder {
 public:
  SimWheelEncoder(SimWorld& world, const hal::Clock& clock, std::size_t wheel, double counts_per_rev)
      : world_(world), clock_(clock), wheel_(wheel), counts_per_rev_(counts_per_rev) {}
  hal::Result<void> open() override;
  void close() override {}
  hal::Result<std::int64_t> count() override;
  std::string describe() const override;

 private:
  SimWorld& world_;
  const hal::Clock& clock_;
  std::size_t wheel_;
  double counts_per_rev_;
  double zero_rad_ = 0.0;
};

}  // namespace touchline::mocks
