#pragma once
// The lifecycle every device follows (as in ros2_control and libcamera):
//
//   construct   parse parameters, no I/O
//   configure() open the device and negotiate; reports valid or adjusted (with what was
//               adjusted), or an Error for invalid
//   start()     begin streaming, turn torque on
//   stop()      the reverse of start; configure() may follow again, without a restart
//
// The base class enforces the order and keeps the health; a backend implements the
// on_* hooks and reports each I/O operation through track().

#include <string>
#include <string_view>

#include "touchline/hal/health.hpp"
#include "touchline/hal/result.hpp"

namespace touchline::hal {

enum class LifecycleState : unsigned char { unconfigured, configured, active };
std::string_view to_string(LifecycleState state);

enum class DeviceKind : unsigned char {
  camera,
  pan_tilt,
  digital_inputs,
  digital_output,
  wheel_drive,
  compass,
  range_sensor,
};
std::string_view to_string(DeviceKind kind);

struct ConfigureReport {
  enum class Outcome : unsigned char { valid, adjusted };
  Outcome outcome = Outcome::valid;
  std::string adjustments;  // what the device changed, for `adjusted` (set-up time: may allocate)

  static ConfigureReport valid() { return {}; }
  static ConfigureReport adjusted(std::string what) { return {Outcome::adjusted, std::move(what)}; }
};

class Device {
 public:
  explicit Device(std::string name) : name_(std::move(name)) {}
  virtual ~Device() = default;
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;

  // The role the board gave this device ("pan_tilt", "drive").
  const std::string& name() const { return name_; }
  virtual DeviceKind kind() const = 0;

  Result<ConfigureReport> configure();
  Result<void> start();
  Result<void> stop();

  LifecycleState state() const { return state_; }
  // Virtual for a decorator (a recording device) that reports the health of the device it wraps.
  virtual const DeviceHealth& health() const { return health_.health(); }

 protected:
  virtual Result<ConfigureReport> on_configure() = 0;
  virtual Result<void> on_start() = 0;
  virtual Result<void> on_stop() = 0;

  // Records the outcome of one I/O operation in the device's health and passes it on.
  template <class T>
  Result<T> track(Result<T> result) {
    if (result.ok()) {
      health_.record_success();
    } else {
      health_.record_error(result.error());
    }
    return result;
  }

  // An error naming this device.
  Error error(ErrorCode code, std::string_view what) const { return Error(code, name_, what); }
  // The device must be active for this call (for the control-loop calls of a backend).
  Result<void> require_active() const;

 private:
  std::string name_;
  LifecycleState state_ = LifecycleState::unconfigured;
  HealthTracker health_;
};

}  // namespace touchline::hal
