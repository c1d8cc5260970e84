#pragma once
// A wheel's quadrature encoder on two GPIO input lines: a reader thread waits on both
// lines' edge events, puts them in time order by the kernel's timestamps and decodes
// them (QuadratureDecoder); the control loop reads the count from an atomic, without a
// lock, a system call or an allocation.
//
// Ordering: an edge stamped well before the moment the reader drains both lines is
// already in its line's kernel queue, whichever line it is on; so each wake-up decodes
// the merged edges stamped up to that moment less a guard of 1 ms and keeps later ones
// for the next, and the two lines' edges are not decoded out of order.
//
// Rate: the kernel (GPIO uAPI v1, as libgpiod 1.6 uses it) queues 16 events per line; an
// edge beyond that, before the reader drains, is lost and shows in missed(). How fast
// this is reliable depends on how promptly the reader thread runs: see
// docs/wheel-control.md.

#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <thread>

#include "touchline/drivers/gpio.hpp"
#include "touchline/drivers/quadrature.hpp"
#include "touchline/hal/motor.hpp"

namespace touchline::drivers {

struct QuadratureEncoderConfig {
  GpioLineSpec a;
  GpioLineSpec b;
  bool invert = false;  // counts the other way (the encoder is mounted mirrored)
  GpioBackend* gpio = nullptr;  // nullptr: libgpiod; tests pass a fake
  // SCHED_FIFO priority of the reader thread (0: the normal scheduler). It must wake
  // within 32 / rate seconds (docs/wheel-control.md); open() fails if it cannot have it.
  int rt_priority = 0;
};

class QuadratureEncoder final : public hal::WheelEncoder {
 public:
  explicit QuadratureEncoder(QuadratureEncoderConfig config) : config_(std::move(config)) {}
  ~QuadratureEncoder() override;
  hal::Result<void> open() override;
  void close() override;
  hal::Result<std::int64_t> count() override;
  std::string describe() const override;

  std::uint64_t missed() const { return missed_.load(std::memory_order_relaxed); }
  std::uint64_t edges() const { return edges_.load(std::memory_order_relaxed); }

 private:
  void read_loop();

  QuadratureEncoderConfig config_;
  std::optional<GpioInput> a_;
  std::optional<GpioInput> b_;
  QuadratureDecoder decoder_;  // the reader thread's alone
  std::thread reader_;
  int stop_fd_ = -1;  // an eventfd that wakes the reader to end
  std::atomic<std::int64_t> count_{0};
  std::atomic<std::uint64_t> missed_{0};
  std::atomic<std::uint64_t> edges_{0};
  std::atomic<int> failure_{0};  // errno of a failed read; the reader has stopped
};

}  // namespace touchline::drivers
