#pragma once
// A fake of the GPIO seam (drivers/gpio.hpp) for unit tests: chips with named lines whose
// physical levels a test drives, with time stamps it chooses. It resolves names through
// the same find_gpio_chip/find_gpio_line as the libgpiod backend, applies active-low as
// the kernel does, queues both-edge events for requested inputs, records outputs, and can
// refuse bias, report a line busy, or fail a line's reads.

#include <cerrno>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "touchline/drivers/gpio.hpp"

namespace touchline::testing {

class FakeGpio final : public drivers::GpioBackend {
 public:
  struct LineState {
    bool physical = false;  // the level on the pin
    bool requested = false;
    bool output = false;
    bool active_low = false;
    drivers::GpioBias bias = drivers::GpioBias::as_is;
    std::string consumer;
    std::vector<drivers::GpioEvent> events;  // waiting, oldest first (reserved: no allocation when read)
    std::optional<hal::Error> read_error;    // every read fails with it while set
  };
  struct Chip {
    drivers::GpioChipInfo info;
    std::vector<LineState> lines;
    bool refuses_bias = false;  // as a kernel before 5.5 or a driver without bias
  };

  Chip& add_chip(std::string name, std::string label, std::vector<std::string> line_names) {
    Chip c;
    c.info = {std::move(name), std::move(label), std::move(line_names)};
    c.lines.resize(c.info.line_names.size());
    for (auto& l : c.lines) l.events.reserve(1024);
    chips_.push_back(std::make_unique<Chip>(std::move(c)));
    return *chips_.back();
  }
  LineState& line(std::size_t chip, unsigned offset) { return chips_.at(chip)->lines.at(offset); }

  // The pin goes to `physical` at `stamp`: an edge event for a requested input if it changed.
  void drive(std::size_t chip, unsigned offset, bool physical, hal::Timestamp stamp) {
    auto& l = line(chip, offset);
    if (l.physical == physical) return;
    l.physical = physical;
    if (l.requested && !l.output) l.events.push_back({physical != l.active_low, stamp});
  }

  hal::Result<drivers::GpioRequest> request(const drivers::GpioLineSpec& spec, drivers::GpioDirection direction,
                                           bool initial_active) override {
    std::vector<drivers::GpioChipInfo> infos;
    for (const auto& c : chips_) infos.push_back(c->info);
    auto index = drivers::find_gpio_chip(spec.chip, spec.line, infos);
    if (!index) return index.error();
    Chip& chip = *chips_[*index];
    auto offset = drivers::find_gpio_line(chip.info, spec.line);
    if (!offset) return offset.error();
    const std::string what = drivers::describe_gpio_line(chip.info, *offset);
    LineState& l = chip.lines[*offset];
    if (l.requested) return hal::Error(hal::ErrorCode::io, what, "busy: held by '" + l.consumer + "'");
    if (spec.bias != drivers::GpioBias::as_is && chip.refuses_bias) {
      return hal::Error(hal::ErrorCode::not_supported, what, "the kernel refused bias");
    }
    l.requested = true;
    l.output = direction == drivers::GpioDirection::output;
    l.active_low = spec.active_low;
    l.bias = spec.bias;
    l.consumer = spec.consumer;
    l.events.clear();
    if (l.output) l.physical = initial_active != spec.active_low;
    if (!l.output && spec.bias == drivers::GpioBias::pull_up) l.physical = true;  // an open pin follows its pull
    if (!l.output && spec.bias == drivers::GpioBias::pull_down) l.physical = false;
    return drivers::GpioRequest{std::make_unique<Line>(l, what), what};
  }

 private:
  class Line final : public drivers::GpioLine {
   public:
    Line(LineState& state, std::string what) : s_(state), what_(std::move(what)) {}
    ~Line() override {
      s_.requested = false;
      s_.events.clear();
    }
    int event_fd() const override { return s_.output ? -1 : 1000; }  // not pollable: tests read directly
    hal::Result<std::size_t> read_events(std::span<drivers::GpioEvent> out) override {
      if (s_.read_error) return *s_.read_error;
      const std::size_t n = std::min(out.size(), s_.events.size());
      std::copy_n(s_.events.begin(), n, out.begin());
      s_.events.erase(s_.events.begin(), s_.events.begin() + static_cast<std::ptrdiff_t>(n));
      return n;
    }
    hal::Result<bool> get() override {
      if (s_.read_error) return *s_.read_error;
      return s_.physical != s_.active_low;
    }
    hal::Result<void> set(bool active) override {
      if (!s_.output) return hal::Error(hal::ErrorCode::invalid_argument, what_, "an input line cannot be set");
      if (s_.read_error) return *s_.read_error;
      s_.physical = active != s_.active_low;
      return hal::ok();
    }

   private:
    LineState& s_;
    std::string what_;
  };

  std::vector<std::unique_ptr<Chip>> chips_;
};

}  // namespace touchline::testing
