#pragma once
// The real ByteTransport: a Linux tty in raw mode (USB-serial adapters such as the U2D2
// or any FTDI cable, on-board UARTs, or a pseudo-terminal in tests). Shared by the
// Dynamixel bus and the NMEA compasses. docs/serial.md says how it is set up and why.
//
// Not thread-safe: one owner (the bus or the compass) calls it from one thread.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "touchline/drivers/monotonic_clock.hpp"
#include "touchline/hal/byte_transport.hpp"
#include "touchline/hal/result.hpp"
#include "touchline/hal/time.hpp"

namespace touchline::drivers {

class UsbHotplugMonitor;
class UsbWatch;

struct SerialOptions {
  // "/dev/ttyUSB0", "/dev/serial/by-id/...", a pty, or "usb:VVVV:PPPP[:SERIAL]": a USB
  // device by identity, resolved to its tty on every open (usb_discovery.hpp).
  std::string path;
  std::uint32_t baud = 1'000'000;    // any rate: standard ones by Bxxx, others by termios2
  bool exclusive = true;             // TIOCEXCL + flock: a second opener gets "busy"
  bool low_latency = true;           // ASYNC_LOW_LATENCY via TIOCSSERIAL where the driver has it
  int ftdi_latency_timer_ms = 1;     // written to sysfs latency_timer on an FTDI port; 0 = leave alone
  std::string sysfs_root = "/sys";   // where the latency timer is looked for (tests use a fake tree)
  UsbHotplugMonitor* usb_monitor = nullptr;  // resolves a usb: path; nullptr: the process's own
};

class SerialPort final : public hal::ByteTransport {
 public:
  // Opens and configures the port. Errors: `disconnected` (no such device),
  // `invalid_argument` (not a tty, bad options), `not_supported` (the driver cannot do the
  // rate), `io` (busy, permission, any other OS error). Every message names the path.
  static hal::Result<std::unique_ptr<SerialPort>> open(const SerialOptions& options);

  ~SerialPort() override;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  // Notes from the last set-up that did not stop it: low latency unsupported, latency
  // timer not writable (with the udev rule that fixes it), a rate the driver rounded.
  const std::vector<std::string>& warnings() const { return warnings_; }

  // The options it was opened with.
  const SerialOptions& options() const { return options_; }

  // Control-loop calls: no allocation, bounded waits.
  hal::Result<void> write_all(std::span<const std::uint8_t> bytes) override;
  hal::Result<std::size_t> read_some(std::span<std::uint8_t> into, hal::Timestamp deadline) override;
  void discard_input() override;
  hal::Timestamp now() const override { return clock_.now(); }
  // The rate the driver reports after set-up (which may differ slightly from the one asked for).
  std::uint32_t baud_rate() const override { return baud_in_effect_; }

  // Closes and opens the same path again, with the same options. Allocates (warnings);
  // it is the recovery path, not the steady state.
  hal::Result<void> reopen() override;
  // The node in use ("/dev/ttyACM0" for a usb: name, once resolved).
  std::string_view describe() const override { return path_; }

  // How long write_all waits for the driver to take `bytes` bytes: their wire time at the
  // line rate plus kWriteMargin (docs/serial.md, "Timeouts").
  static hal::Duration write_budget(std::size_t bytes, std::uint32_t baud);
  static constexpr hal::Duration kWriteMargin = std::chrono::milliseconds{50};

 private:
  explicit SerialPort(SerialOptions options) : options_(std::move(options)), path_(options_.path) {}

  hal::Result<void> open_device();
  hal::Result<void> resolve_usb_name();
  void close_device();
  hal::Result<void> configure_line();
  void configure_low_latency();
  hal::Error os_error(const char* operation, int error_number) const;
  hal::Error hangup_error() const;
  bool hung_up() const;

  SerialOptions options_;
  std::string path_;  // the node: options_.path, or what its usb: name resolved to
  UsbHotplugMonitor* usb_monitor_ = nullptr;
  std::shared_ptr<const UsbWatch> watch_;  // for a usb: name
  bool usb_failed_ = false;                // the last resolve found nothing ...
  std::uint64_t failed_generation_ = 0;    // ... at this generation of the watch
  MonotonicClock clock_;
  int fd_ = -1;
  bool holds_exclusive_ = false;  // we set TIOCEXCL, so we clear it on close
  std::uint32_t baud_in_effect_ = 0;
  std::vector<std::string> warnings_;
};

}  // namespace touchline::drivers
