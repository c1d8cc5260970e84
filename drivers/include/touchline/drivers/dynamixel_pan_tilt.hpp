#pragma once
// The pan/tilt head on two Dynamixel servos in joint mode (the AVBSLS robot's two AX-12s,
// or a pair of XL430s on a U2D2), over a DynamixelBus.
//
// configure() opens the port, pings both servos and checks that they are the models the
// board names, reads each one's status return level and return delay (so the bus waits
// for exactly the replies that come), and compares the servos' own angle limits with the
// board's: a board that asks for more than a servo allows is `adjusted` to the servo's.
// start() turns torque on; stop() turns it off.
//
// command() writes both goals and speeds in one sync write; read_state() reads both
// present positions (and speeds) in one sync read on 2.0, two reads on 1.0, and stamps
// the state with the pan servo's reply time less its wire time.
//
// Recovery: a servo that reports overload or overheating has cut its torque (its shutdown
// setting). The head records a device fault, waits `recovery_backoff`, then re-enables
// torque (1.0) or reboots the servo and re-enables it (2.0), and says so in
// last_recovery(). Nothing here sleeps: the back-off is a time checked on the next call.
//
// A line that goes away (the USB adapter unplugged: `disconnected`) is reopened by the
// next command() or read_state(), at most once per reopen_interval (a usb: port is
// resolved again, onto whatever node the adapter comes back as); once it is back, torque
// is enabled again and the head carries on. reopens() counts the times.

#include <chrono>
#include <cstdint>
#include <array>
#include <functional>
#include <memory>
#include <string>

#include "touchline/dynamixel/bus.hpp"
#include "touchline/dynamixel/control_table.hpp"
#include "touchline/hal/byte_transport.hpp"
#include "touchline/hal/pan_tilt.hpp"

namespace touchline::drivers {

struct DynamixelAxis {
  std::uint8_t id = 1;
  double zero_rad = 0.0;  // the servo angle that is straight ahead (pan) or level (tilt)
  int direction = 1;      // +1: a larger servo angle is left (pan) or up (tilt); -1 the reverse
};

struct DynamixelPanTiltConfig {
  dynamixel::Protocol protocol = dynamixel::Protocol::v1;
  const dynamixel::ModelInfo* model = nullptr;  // both servos
  DynamixelAxis pan{1, 0.0, 1};
  DynamixelAxis tilt{2, 0.0, 1};
  hal::PanTiltLimits limits;
  hal::Duration latency_allowance = std::chrono::microseconds(1500);
  hal::Duration recovery_backoff = std::chrono::milliseconds(500);
  hal::Duration reopen_interval = std::chrono::milliseconds(500);  // after the line was lost
  std::function<void(dynamixel::TraceDirection, std::span<const std::uint8_t>)> trace;
};

// Opens the line the servos are on (a SerialPort, or the emulator); called by configure().
using TransportOpener = std::function<hal::Result<std::unique_ptr<hal::ByteTransport>>()>;

class DynamixelPanTilt final : public hal::PanTiltHead {
 public:
  // Throws std::invalid_argument when the model lacks the items a head needs.
  DynamixelPanTilt(std::string name, TransportOpener open, DynamixelPanTiltConfig config);

  hal::PanTiltLimits limits() const override { return config_.limits; }
  hal::Result<void> command(const hal::PanTiltCommand& goal) override;
  hal::Result<hal::PanTiltState> read_state(hal::Duration timeout) override;

  // What the last recovery did, e.g. "ID 2 overload: torque re-enabled after 500 ms"; empty
  // before the first.
  std::string_view last_recovery() const { return {recovery_text_.data(), recovery_length_}; }
  std::uint64_t recoveries() const { return recoveries_; }
  std::uint64_t reopens() const { return reopens_; }
  dynamixel::DynamixelBus* bus() { return bus_.get(); }

 private:
  hal::Result<hal::ConfigureReport> on_configure() override;
  hal::Result<void> on_start() override;
  hal::Result<void> on_stop() override;

  struct Items {
    const dynamixel::ControlItem* torque_enable;
    const dynamixel::ControlItem* goal_position;
    const dynamixel::ControlItem* goal_speed;  // moving_speed (AX, MX 1.0) or profile_velocity (2.0)
    const dynamixel::ControlItem* present_position;
    const dynamixel::ControlItem* present_speed;  // present_speed or present_velocity
    const dynamixel::ControlItem* min_limit;      // cw_angle_limit or min_position_limit
    const dynamixel::ControlItem* max_limit;
    const dynamixel::ControlItem* return_delay;
    const dynamixel::ControlItem* return_level;
  };
  static Items find_items(const dynamixel::ModelInfo& model);

  double servo_angle(const DynamixelAxis& axis, double head_rad) const;
  double head_angle(const DynamixelAxis& axis, double servo_rad) const;
  hal::Result<void> set_torque(bool on);
  hal::Result<void> write_goal(const hal::PanTiltCommand& goal);
  hal::Result<hal::PanTiltState> read_now();
  // Notes a hardware fault in a reply; returns the device fault to report.
  hal::Result<void> check_fault(const dynamixel::Reply& reply);
  void maybe_recover();
  // The line was lost: reopen it (rate-limited) and enable torque again.
  hal::Result<void> reconnect();
  template <class T>
  hal::Result<T> note_loss(hal::Result<T> result);
  void note_recovery(const char* fmt, ...);

  TransportOpener open_;
  DynamixelPanTiltConfig config_;
  Items items_;
  std::unique_ptr<hal::ByteTransport> port_;
  std::unique_ptr<dynamixel::DynamixelBus> bus_;
  hal::PanTiltState last_;
  // Recovery after a hardware fault.
  bool faulted_ = false;
  std::uint8_t faulted_id_ = 0;
  std::uint8_t faulted_error_ = 0;
  hal::Timestamp recover_at_;
  std::uint64_t recoveries_ = 0;
  std::array<char, 160> recovery_text_{};
  std::size_t recovery_length_ = 0;
  // Recovery after the line was lost.
  bool line_lost_ = false;
  hal::Timestamp next_reopen_;
  std::uint64_t reopens_ = 0;
};

}  // namespace touchline::drivers
