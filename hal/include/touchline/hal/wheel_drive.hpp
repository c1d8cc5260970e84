#pragma once
// Wheels with encoders (two for a differential drive, three or four for an omni base).
// The backend runs the wheel-speed loop (the PID of drivers/, or the simulator's motor
// model); the caller sets wheel speeds and reads encoder counts.

#include <array>
#include <cstddef>
#include <cstdint>

#include "touchline/hal/device.hpp"
#include "touchline/hal/time.hpp"

namespace touchline::hal {

inline constexpr std::size_t kMaxWheels = 4;

struct WheelSpeeds {
  std::array<double, kMaxWheels> rad_s{};  // wheel angular speed; first wheel_count() used
};

struct EncoderSample {
  std::array<std::int64_t, kMaxWheels> counts{};  // accumulated since start(), never wraps
  Timestamp stamp;                                 // when the counts were latched
};

// A differential drive has two wheels on one axle (wheel 0 left, wheel 1 right); an omni
// base has three or four omni wheels on a circle round its centre, each rolling along
// the circle's tangent (the ERSOW robot and most RoboCup middle-size robots).
enum class DriveBase : unsigned char { differential, omni };

struct WheelGeometry {
  DriveBase base = DriveBase::differential;
  std::size_t wheel_count = 2;
  double wheel_radius_m = 0.0;
  double wheel_base_m = 0.0;        // differential: distance between the two wheels
  double base_radius_m = 0.0;       // omni: centre of the robot to each wheel's contact point
  // omni: where each wheel sits, counter-clockwise from the robot's forward (x) axis. A
  // positive wheel speed drives the robot counter-clockwise about its centre.
  std::array<double, kMaxWheels> wheel_angle_rad{};
  double counts_per_revolution = 0.0;
  double max_wheel_speed_rad_s = 0.0;
};

class WheelDrive : public Device {
 public:
  using Device::Device;
  DeviceKind kind() const final { return DeviceKind::wheel_drive; }

  virtual const WheelGeometry& geometry() const = 0;
  // A speed beyond max_wheel_speed_rad_s is ErrorCode::invalid_argument.
  virtual Result<void> set_wheel_speeds(const WheelSpeeds& speeds) = 0;
  virtual Result<EncoderSample> read_encoders() = 0;

  // A backend that closes the wheel-speed loops itself in software (the `pid` backends)
  // says so, and the robot then calls run_loops() every tick of its `wheels` task, in the
  // fast rate group. A backend whose wheels follow their speeds on their own (the
  // simulator's motor model, a motor controller board) keeps the defaults.
  virtual bool runs_loops() const { return false; }
  virtual Result<void> run_loops(Timestamp /*now*/) { return Result<void>(); }
};

}  // namespace touchline::hal
