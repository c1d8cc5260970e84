#pragma once
// GPIO lines through the kernel's GPIO character devices (docs/gpio.md): one input with
// both-edge events (an IR ball detector, an encoder channel) or one output (the roller
// motor, an H-bridge direction pin), requested by chip and line, released on destruction.
//
// GpioInput and GpioOutput call a small seam, GpioBackend: the libgpiod 1.6 backend
// (libgpiod_backend()) today; libgpiod 2.x can be a second implementation behind the
// same seam, and unit tests use a fake (tests/support/fake_gpio.hpp). Both real and fake
// resolve chip and line names through find_gpio_chip() and find_gpio_line(), so their
// errors read the same.
//
// Levels are logical: `active` is true when the line is asserted, the request's
// active-low applied by the kernel. Not thread-safe: one owner per line.

#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "touchline/hal/result.hpp"
#include "touchline/hal/time.hpp"

namespace touchline::drivers {

enum class GpioBias : unsigned char { as_is, disable, pull_up, pull_down };
std::string_view to_string(GpioBias bias);  // "as-is", "disable", "pull-up", "pull-down"
// The bias of one of those names (a board file's); as-is for any other.
GpioBias gpio_bias_named(std::string_view name);

struct GpioLineSpec {
  std::string chip;  // "gpiochip0", a label ("pinctrl-bcm2711", "gpio-sim.0-node0") or "/dev/gpiochip0"
  std::string line;  // a line name ("GPIO17") or a decimal offset ("17")
  bool active_low = false;
  GpioBias bias = GpioBias::as_is;
  std::string consumer = "touchline";  // shown by gpioinfo while the line is held
};

struct GpioEvent {
  bool active = false;   // the logical level after the edge
  hal::Timestamp stamp;  // the kernel's timestamp of the edge, CLOCK_MONOTONIC
};

// --- the seam ----------------------------------------------------------------------------

// One requested line. The calls below are the control-loop ones: no allocation, no blocking.
class GpioLine {
 public:
  virtual ~GpioLine() = default;
  // A file descriptor that polls readable when events wait (-1 for an output).
  virtual int event_fd() const = 0;
  // Up to out.size() waiting events, oldest first; 0 when none wait.
  virtual hal::Result<std::size_t> read_events(std::span<GpioEvent> out) = 0;
  virtual hal::Result<bool> get() = 0;
  virtual hal::Result<void> set(bool active) = 0;
};

enum class GpioDirection : unsigned char { input, output };

struct GpioRequest {
  std::unique_ptr<GpioLine> line;
  std::string description;  // "gpiochip0 line 17 (GPIO17)"
};

// Opens chips and requests lines (set-up time: may allocate). An input is requested with
// both-edge events; an output starts at `initial_active`. Errors name the chip and line:
// `disconnected` (no such chip or line, with what exists), `io` (busy, permission, other
// OS errors), `not_supported` (the kernel refused the flags, bias for instance).
class GpioBackend {
 public:
  virtual ~GpioBackend() = default;
  virtual hal::Result<GpioRequest> request(const GpioLineSpec& spec, GpioDirection direction, bool initial_active) = 0;
};

// The libgpiod 1.6 backend (the kernel's v1 uAPI). Stateless; lives for the program.
GpioBackend& libgpiod_backend();

// What a backend knows of one chip, to resolve names against.
struct GpioChipInfo {
  std::string name;                     // "gpiochip0"
  std::string label;                    // "pinctrl-bcm2711"
  std::vector<std::string> line_names;  // one per offset; "" for an unnamed line
};

// The index in `chips` of the chip `wanted` names (its name, label or /dev path), or an
// error about `line` (as asked: "gpiochip7 line GPIO17: no such GPIO chip") listing the
// chips there are (and the nearest name to a typo).
hal::Result<std::size_t> find_gpio_chip(std::string_view wanted, std::string_view line,
                                        std::span<const GpioChipInfo> chips);
// The offset of `wanted` (a line name or a decimal offset) on `chip`, or an error listing
// its lines (and the nearest name to a typo).
hal::Result<unsigned> find_gpio_line(const GpioChipInfo& chip, std::string_view wanted);
// "gpiochip0 line 17 (GPIO17)", or "gpiochip0 line 17" for an unnamed line.
std::string describe_gpio_line(const GpioChipInfo& chip, unsigned offset);

// --- the lines ---------------------------------------------------------------------------

class GpioInput {
 public:
  static hal::Result<GpioInput> open(const GpioLineSpec& spec) { return open(spec, libgpiod_backend()); }
  static hal::Result<GpioInput> open(const GpioLineSpec& spec, GpioBackend& backend);

  int event_fd() const { return line_->event_fd(); }
  // Non-blocking: the events waiting, up to out.size(), oldest first. Never allocates.
  hal::Result<std::size_t> read_events(std::span<GpioEvent> out) { return line_->read_events(out); }
  hal::Result<bool> level() { return line_->get(); }
  std::string_view describe() const { return description_; }

 private:
  explicit GpioInput(GpioRequest r) : line_(std::move(r.line)), description_(std::move(r.description)) {}
  std::unique_ptr<GpioLine> line_;
  std::string description_;
};

class GpioOutput {
 public:
  static hal::Result<GpioOutput> open(const GpioLineSpec& spec, bool initial_active) {
    return open(spec, initial_active, libgpiod_backend());
  }
  static hal::Result<GpioOutput> open(const GpioLineSpec& spec, bool initial_active, GpioBackend& backend);

  hal::Result<void> set(bool active);
  // The level last set successfully (the initial one until then).
  bool commanded() const { return commanded_; }
  std::string_view describe() const { return description_; }

 private:
  GpioOutput(GpioRequest r, bool initial)
      : line_(std::move(r.line)), description_(std::move(r.description)), commanded_(initial) {}
  std::unique_ptr<GpioLine> line_;
  std::string description_;
  bool commanded_;
};

}  // namespace touchline::drivers
