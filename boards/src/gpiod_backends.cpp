// The GPIO backends a board may name (docs/gpio.md), on libgpiod 1.6:
//
//   [devices.ball_sensors]
//   backend = "gpiod"
//   channels = ["ball_left", "ball_right"]
//   chip = "gpiochip0"                # name, label ("pinctrl-bcm2711") or /dev path
//   lines = ["GPIO17", "GPIO27"]      # one per channel: line names or offsets ("17")
//   active_low = true                 # IR detectors pull their output low on the ball
//   bias = "pull-up"                  # as-is, disable, pull-up, pull-down
//   debounce_us = 2000
//
//   [devices.roller]
//   backend = "gpiod"
//   chip = "gpiochip0"
//   line = "GPIO22"

#include <chrono>
#include <string>

#include "touchline/boards/registry.hpp"
#include "touchline/drivers/gpio_devices.hpp"

namespace touchline::boards {

namespace {

ParamSpec chip_key() {
  return required_string("chip", "the GPIO chip: its name (gpiochip0), label (pinctrl-bcm2711) or path (/dev/gpiochip0)");
}
ParamSpec active_low_key() {
  return ParamSpec{"active_low", ParamType::boolean, false, ParamValue(false), std::nullopt, std::nullopt, 0, {},
                   "the line is asserted when low (the logical level is inverted)"};
}

}  // namespace

void add_gpiod_backends(Registry& r) {
  r.add_backend(
      {hal::DeviceKind::digital_inputs,
       "gpiod",
       {chip_key(),
        ParamSpec{"lines", ParamType::string_array, true, std::nullopt, std::nullopt, std::nullopt, 0, {},
                  "one line per channel: names (\"GPIO17\") or decimal offsets (\"17\")"},
        active_low_key(),
        optional_string("bias", "as-is", "the lines' bias (needs Linux 5.5+)", {"as-is", "disable", "pull-up", "pull-down"}),
        optional_integer("debounce_us", 2000, 0, 1'000'000,
                         "a line's level must hold this long to count (0: every edge counts)"),
        optional_string("consumer", "touchline", "the label the lines carry while held (gpioinfo shows it)")},
       false,
       [](const DeviceSpec& spec, BuildContext& ctx) -> std::unique_ptr<hal::Device> {
         const auto& p = spec.backend_params;
         const auto& names = spec.role_params.strings("channels");
         const auto& lines = p.strings("lines");  // one per channel: checked at load
         std::vector<drivers::GpioInputChannel> channels;
         for (std::size_t i = 0; i < names.size(); ++i) {
           channels.push_back({names[i],
                               {p.string("chip"), lines[i], p.boolean("active_low"), drivers::gpio_bias_named(p.string("bias")),
                                p.string("consumer")}});
         }
         return std::make_unique<drivers::GpioDigitalInputs>(
             spec.role, std::move(channels), std::chrono::microseconds(p.integer("debounce_us")), ctx.clock);
       },
       "GPIO lines through the kernel's character devices (libgpiod 1.6), debounced, with edge timestamps",
       [](const DeviceSpec& spec, const ProblemReport& report) {
         const auto channels = spec.role_params.strings("channels").size();
         const auto lines = spec.backend_params.strings("lines").size();
         if (lines != channels) {
           report("lines", "needs one line per channel: " + std::to_string(channels) + " channels, " +
                               std::to_string(lines) + " lines");
         }
       }});

  r.add_backend({hal::DeviceKind::digital_output,
                 "gpiod",
                 {chip_key(), required_string("line", "the line: its name (\"GPIO22\") or decimal offset (\"22\")"),
                  active_low_key()},
                 false,
                 [](const DeviceSpec& spec, BuildContext&) -> std::unique_ptr<hal::Device> {
                   const auto& p = spec.backend_params;
                   return std::make_unique<drivers::GpioDigitalOutput>(
                       spec.role, drivers::GpioLineSpec{p.string("chip"), p.string("line"), p.boolean("active_low"),
                                                        drivers::GpioBias::as_is, "touchline"});
                 },
                 "a GPIO output line (libgpiod 1.6); off until commanded and when stopped",
                 {}});
}

}  // namespace touchline::boards
