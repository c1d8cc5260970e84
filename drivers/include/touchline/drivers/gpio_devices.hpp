#pragma once
// The HAL devices on GPIO lines (docs/gpio.md): a bank of debounced inputs (the IR ball
// detectors, backend `gpiod` of the ball_sensors role) and one output (roller, kicker,
// status LED). The lines are requested at configure() and released with the device.
//
// Inputs: each line's kernel edges go through its own EdgeDebouncer; read_edges() gives
// the clean edges of all lines in time order, read() the debounced level. The control
// loop's calls drain the kernel's queues without blocking and allocate nothing. A line
// that errors degrades the device's health (its message names the chip and line).
//
// The kernel keeps 16 events per line and drops the newer ones beyond (a bouncing line
// between two reads): then the level the events tell is not the line's. So each read
// also asks the line's level; a difference that is still there at the next read (not
// an edge in flight) becomes a raw edge at that time, counted in resyncs().

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "touchline/drivers/debounce.hpp"
#include "touchline/drivers/gpio.hpp"
#include "touchline/hal/clock.hpp"
#include "touchline/hal/digital_io.hpp"

namespace touchline::drivers {

struct GpioInputChannel {
  std::string name;  // the channel's name in the HAL ("ball_left")
  GpioLineSpec line;
};

class GpioDigitalInputs final : public hal::DigitalInputs {
 public:
  static constexpr std::size_t kEdgeCapacity = 64;  // clean edges waiting to be read

  // `clock` must count as the kernel's event stamps do (CLOCK_MONOTONIC: MonotonicClock).
  GpioDigitalInputs(std::string name, std::vector<GpioInputChannel> channels, hal::Duration debounce,
                    const hal::Clock& clock, GpioBackend& backend = libgpiod_backend());

  std::size_t channel_count() const override { return channels_.size(); }
  std::string_view channel_name(std::size_t channel) const override { return channels_.at(channel).name; }
  hal::Result<hal::DigitalSample> read(std::size_t channel) override;
  hal::Result<std::size_t> read_edges(std::span<hal::DigitalEdge> out) override;

  // "gpiochip0 line 17 (GPIO17)" once configured.
  std::string_view line_description(std::size_t channel) const;
  std::uint64_t glitches(std::size_t channel) const;  // bursts the debounce swallowed
  std::uint64_t edges_lost() const;                   // clean edges dropped because nobody read them
  std::uint64_t resyncs() const { return resyncs_; }  // levels corrected after the kernel dropped events

 private:
  hal::Result<hal::ConfigureReport> on_configure() override;
  hal::Result<void> on_start() override;
  hal::Result<void> on_stop() override { return hal::ok(); }

  // Drains every line's kernel events into its debouncer and the clean edges into the
  // queue; records the outcome in the health (once per instant).
  void pump();
  void push_edge(const hal::DigitalEdge& edge);
  struct Line;
  // Compares the line's level with the one its events told (see above).
  void resync(Line& line);

  struct Line {
    GpioInput input;
    EdgeDebouncer debounce;
    std::optional<hal::Error> error;  // the last pump's error on this line
    bool level_differs = false;       // the last pump found the line's level not the events' one
  };

  std::vector<GpioInputChannel> channels_;
  hal::Duration debounce_;
  const hal::Clock& clock_;
  GpioBackend& backend_;
  std::vector<Line> lines_;
  std::array<hal::DigitalEdge, kEdgeCapacity> edges_{};
  std::size_t edge_count_ = 0;
  std::uint64_t edges_lost_ = 0;
  std::uint64_t resyncs_ = 0;
  hal::Timestamp last_pump_;
  bool pumped_ = false;
};

class GpioDigitalOutput final : public hal::DigitalOutput {
 public:
  GpioDigitalOutput(std::string name, GpioLineSpec line, GpioBackend& backend = libgpiod_backend());

  hal::Result<void> write(bool active) override;
  bool commanded() const override { return output_ ? output_->commanded() : false; }
  std::string_view line_description() const { return output_ ? output_->describe() : std::string_view{}; }

 private:
  hal::Result<hal::ConfigureReport> on_configure() override;
  hal::Result<void> on_start() override { return hal::ok(); }
  hal::Result<void> on_stop() override;  // an output is off when its device stops

  GpioLineSpec spec_;
  GpioBackend& backend_;
  std::optional<GpioOutput> output_;
};

}  // namespace touchline::drivers
