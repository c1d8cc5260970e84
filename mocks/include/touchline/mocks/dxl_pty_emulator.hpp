#pragma once
// DxlBusEmulator on a pseudo-terminal.

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <utility>

#include "touchline/hal/result.hpp"
#include "touchline/hal/time.hpp"
#include "touchline/mocks/dxl_bus_emulator.hpp"

namespace touchline::mocks {

// The emulator on a pseudo-terminal: `touchline dxl emulate`, and tests of the real serial
// code. start() opens a pty pair in raw mode, serves the bus on its own thread (reading the
// master, feeding receive(), writing each reply when it is due, moving the servos in between)
// until stop() or destruction. The emulator's own end of the slave stays open, so a client
// may close and reopen the slave at will. Time is CLOCK_MONOTONIC.
//
// While it runs, the serving thread owns receive/advance/take_replies; other threads may use
// the emulator's thread-safe calls (set_faults, faults, read_item, write_item, counters).
class PtyEmulator {
 public:
  // `link_path`, when given, is made a symbolic link to the slave (a path the user can type,
  // e.g. /tmp/ttyDXL); an existing symlink there is replaced, anything else is an error.
  // Errors: io (no pty, no thread, the link), each message naming what failed.
  static hal::Result<std::unique_ptr<PtyEmulator>> start(std::unique_ptr<DxlBusEmulator> bus,
                                                         std::string link_path = {});
  // The same emulator served on a tty that already exists, e.g. the gadget side of a USB
  // serial gadget (/dev/ttyGS0 in the kernel bench), put in raw mode. A hang-up there (the
  // host side unplugged) pauses the serving; it carries on when the line is back.
  static hal::Result<std::unique_ptr<PtyEmulator>> serve_tty(std::unique_ptr<DxlBusEmulator> bus,
                                                             const std::string& tty_path);
  ~PtyEmulator();
  PtyEmulator(const PtyEmulator&) = delete;
  PtyEmulator& operator=(const PtyEmulator&) = delete;

  // The slave's path, e.g. "/dev/pts/7".
  const std::string& path() const { return path_; }
  // The symlink made by start(); empty when none was asked for.
  const std::string& link_path() const { return link_path_; }
  DxlBusEmulator& bus() { return *bus_; }

  // Stops serving, closes the pty and removes the symlink (if it still points to the slave).
  // Idempotent.
  void stop();

  // How long the thread sleeps, at most, when no reply is due: the motion model's step while
  // nobody talks to the bus.
  static constexpr hal::Duration kIdleStep = std::chrono::milliseconds{10};

 private:
  explicit PtyEmulator(std::unique_ptr<DxlBusEmulator> bus) : bus_(std::move(bus)) {}
  void serve();
  void write_due_replies();
  void reopen_tty();

  std::unique_ptr<DxlBusEmulator> bus_;
  int master_fd_ = -1;
  int slave_fd_ = -1;  // kept open: with no slave open, the master would report hang-ups
  int wake_fd_ = -1;   // eventfd that wakes the thread for stop()
  std::string path_;
  bool served_tty_ = false;  // serve_tty(): path_ is a tty of someone else's, reopened after a hang-up
  std::string link_path_;
  std::atomic<bool> stopping_{false};
  std::thread thread_;
  std::array<std::uint8_t, 1024> reply_bytes_{};
};

}  // namespace touchline::mocks
