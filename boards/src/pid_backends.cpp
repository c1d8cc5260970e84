// The `pid` drive backend (docs/wheel-control.md): the wheel-speed loops in software, one
// per wheel, each driving an H-bridge (a Linux PWM channel and a direction GPIO) from a
// quadrature encoder on two GPIO lines. One entry per wheel in each list, in wheel order
// (left, right for a differential drive):
//
//   [devices.drive]
//   backend = "pid"
//   wheel_radius_m = 0.03 ...              # the drive role's geometry
//   pwm_chip = 0                           # /sys/class/pwm/pwmchip0
//   pwm_channels = [0, 1]
//   direction_chip = "gpiochip0"
//   direction_lines = ["GPIO5", "GPIO6"]
//   encoder_chip = "gpiochip0"
//   encoder_a = ["GPIO17", "GPIO22"]
//   encoder_b = ["GPIO18", "GPIO23"]
//   mirrored = ["right"]                   # wheels whose motor and encoder turn the other way
//   kp = 0.05 ...                          # the loop (wheel_loop_params)

#include <cmath>
#include <string>

#include "touchline/boards/drive_geometry.hpp"
#include "touchline/boards/registry.hpp"
#include "touchline/control/pid_wheel_drive.hpp"
#include "touchline/drivers/hbridge_motor.hpp"
#include "touchline/drivers/quadrature_encoder.hpp"
#include "wheel_loop_params.hpp"

namespace touchline::boards {

namespace {

ParamSpec string_list(std::string key, std::string help) {
  return ParamSpec{std::move(key), ParamType::string_array, true, std::nullopt, std::nullopt, std::nullopt, 0, {},
                   std::move(help)};
}

}  // namespace

void add_pid_backends(Registry& r) {
  std::vector<ParamSpec> params = {
      required_integer("pwm_chip", 0, 1024, "the PWM chip: N of /sys/class/pwm/pwmchipN"),
      ParamSpec{"pwm_channels", ParamType::number_array, true, std::nullopt, 0.0, 1024.0, 0, {},
                "each wheel's PWM channel on that chip, in wheel order"},
      optional_integer("pwm_period_ns", 50000, 1000, 100'000'000, "PWM period (50000: 20 kHz)"),
      ParamSpec{"pwm_inverted", ParamType::boolean, false, ParamValue(false), std::nullopt, std::nullopt, 0, {},
                "the bridges are on while the PWM line is low"},
      required_string("direction_chip", "GPIO chip of the direction lines (name, label or /dev path)"),
      string_list("direction_lines", "each wheel's direction line (name or offset), active = reverse"),
      ParamSpec{"direction_active_low", ParamType::boolean, false, ParamValue(false), std::nullopt, std::nullopt, 0,
                {}, "the direction lines are active low"},
      required_string("encoder_chip", "GPIO chip of the encoder lines"),
      string_list("encoder_a", "each wheel's encoder channel A line"),
      string_list("encoder_b", "each wheel's encoder channel B line"),
      optional_string("encoder_bias", "as-is", "bias of the encoder lines (open-collector encoders need pull-up)",
                      {"as-is", "disable", "pull-up", "pull-down"}),
      ParamSpec{"mirrored", ParamType::string_array, false, ParamValue(std::vector<std::string>{}), std::nullopt,
                std::nullopt, 0, {}, "wheels whose motor and encoder turn the other way for forward (e.g. [\"right\"])"},
      optional_integer("encoder_rt_priority", 0, 0, 99,
                       "SCHED_FIFO priority of the encoders' reader threads (0: normal; see docs/wheel-control.md)"),
      optional_string("consumer", "touchline-drive", "the lines' consumer label (shown by gpioinfo)"),
  };
  for (auto& p : wheel_loop_params()) params.push_back(std::move(p));
  r.add_backend(
      {hal::DeviceKind::wheel_drive, "pid", std::move(params), false,
       [](const DeviceSpec& spec, BuildContext& ctx) -> std::unique_ptr<hal::Device> {
         const auto& p = spec.backend_params;
         const auto geometry = drive_geometry(spec.role_params);
         const auto& mirrored = p.strings("mirrored");
         std::vector<control::PidWheel> wheels;
         for (std::size_t i = 0; i < geometry.wheel_count; ++i) {
           const std::string name = wheel_name(geometry, i);
           const bool flip = std::find(mirrored.begin(), mirrored.end(), name) != mirrored.end();
           drivers::HBridgeConfig m;
           m.pwm.chip = static_cast<int>(p.integer("pwm_chip"));
           m.pwm.channel = static_cast<int>(std::lround(p.numbers("pwm_channels")[i]));
           m.pwm.period_ns = p.integer("pwm_period_ns");
           m.pwm.inverted = p.boolean("pwm_inverted");
           m.direction = {p.string("direction_chip"), p.strings("direction_lines")[i], p.boolean("direction_active_low"),
                          drivers::GpioBias::as_is, p.string("consumer")};
           m.invert = flip;
           drivers::QuadratureEncoderConfig e;
           const auto bias = drivers::gpio_bias_named(p.string("encoder_bias"));
           e.a = {p.string("encoder_chip"), p.strings("encoder_a")[i], false, bias, p.string("consumer")};
           e.b = {p.string("encoder_chip"), p.strings("encoder_b")[i], false, bias, p.string("consumer")};
           e.invert = flip;
           e.rt_priority = static_cast<int>(p.integer("encoder_rt_priority"));
           wheels.push_back({name, std::make_unique<drivers::HBridgeMotor>(m),
                             std::make_unique<drivers::QuadratureEncoder>(e)});
         }
         return std::make_unique<control::PidWheelDrive>(spec.role, ctx.clock, geometry,
                                                          wheel_loop_config(p, geometry), std::move(wheels));
       },
       "wheel-speed PID loops in software: H-bridges on Linux PWM with direction GPIOs, quadrature encoders on GPIO",
       [](const DeviceSpec& spec, const ProblemReport& report) {
         const auto& p = spec.backend_params;
         const auto geometry = drive_geometry(spec.role_params);
         const std::size_t n = geometry.wheel_count;
         auto one_per_wheel = [&](const std::string& key, std::size_t size) {
           if (size != n) {
             report(key, "needs one entry per wheel: " + std::to_string(n) + " wheels, " + std::to_string(size) +
                             " entries");
           }
         };
         one_per_wheel("pwm_channels", p.numbers("pwm_channels").size());
         one_per_wheel("direction_lines", p.strings("direction_lines").size());
         one_per_wheel("encoder_a", p.strings("encoder_a").size());
         one_per_wheel("encoder_b", p.strings("encoder_b").size());
         for (double c : p.numbers("pwm_channels")) {
           if (c != std::floor(c)) report("pwm_channels", "must be whole channel numbers, found " + std::to_string(c));
         }
         std::vector<std::string> names;
         for (std::size_t i = 0; i < n; ++i) names.push_back(wheel_name(geometry, i));
         for (const auto& m : p.strings("mirrored")) {
           if (std::find(names.begin(), names.end(), m) == names.end()) {
             std::string list;
             for (const auto& w : names) list += (list.empty() ? "" : ", ") + w;
             report("mirrored", "names no wheel '" + m + "'; the wheels are " + list);
           }
         }
       }});
}

}  // namespace touchline::boards
