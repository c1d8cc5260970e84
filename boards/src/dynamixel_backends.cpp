// The Dynamixel backends a board may name: the pan/tilt head on two servos. Its line is a
// serial port (a path, or a usb: identity resolved on every open) or the bus emulator in this process ("emulator:AX-12A:1,AX-12A:2"),
// so that a simulated robot exercises the real driver.

#include "touchline/boards/dynamixel_line.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "touchline/boards/registry.hpp"
#include "touchline/drivers/dynamixel_pan_tilt.hpp"
#include "touchline/drivers/serial_port.hpp"
#include "touchline/dynamixel/control_table.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/mocks/dxl_bus_emulator.hpp"
#include "touchline/mocks/dxl_emulator_transport.hpp"
#include "touchline/mocks/dxl_pty_emulator.hpp"
#include "touchline/mocks/sim_world.hpp"

namespace touchline::boards {

namespace dxl = dynamixel;

namespace {
constexpr std::string_view kEmulatorPrefix = "emulator:";
}

bool is_emulator_port(std::string_view port) { return port.substr(0, kEmulatorPrefix.size()) == kEmulatorPrefix; }

hal::Result<std::unique_ptr<hal::ByteTransport>> open_dynamixel_line(const DynamixelLine& line) {
  if (is_emulator_port(line.port)) {
    auto servos = mocks::parse_servo_list(std::string_view(line.port).substr(kEmulatorPrefix.size()));
    if (!servos) return servos.error();
    std::unique_ptr<mocks::DxlBusEmulator> bus;
    try {
      bus = std::make_unique<mocks::DxlBusEmulator>(line.protocol, *servos, line.baud);
    } catch (const std::invalid_argument& e) {
      return hal::Error(hal::ErrorCode::invalid_argument, line.port, e.what());
    }
    if (line.on_emulator) line.on_emulator(*bus);
    // On a virtual clock the replies are instant (virtual time does not wait); on the real
    // one they come after their wire time and return delay, as a real bus's do.
    std::unique_ptr<hal::ByteTransport> t;
    if (line.clock != nullptr && line.clock->is_virtual()) {
      t = std::make_unique<mocks::EmulatorTransport>(std::move(bus), *line.clock);
    } else {
      t = std::make_unique<mocks::EmulatorTransport>(std::move(bus));
    }
    return t;
  }
  drivers::SerialOptions o;
  o.path = line.port;
  o.baud = line.baud;
  auto port = drivers::SerialPort::open(o);
  if (!port) return port.error();
  if (line.warnings != nullptr) {
    for (const auto& w : (*port)->warnings()) line.warnings->push_back(w);
  }
  std::unique_ptr<hal::ByteTransport> t = std::move(*port);
  return t;
}

namespace {

dxl::Protocol protocol_of(const ParamSet& p) { return p.integer("protocol") == 2 ? dxl::Protocol::v2 : dxl::Protocol::v1; }

// The servo angle that is the middle of its range (AX: 150 degrees; X series: 180).
double middle_rad(const dxl::ModelInfo& model) {
  const auto* goal = model.item("goal_position");
  if (goal == nullptr) return 0.0;
  const std::int64_t lo = std::max<std::int64_t>(goal->min_raw, 0);
  return dxl::to_si(*goal, (lo + goal->max_raw + 1) / 2);
}

ParamSpec integer_key(std::string key, std::int64_t def, double lo, double hi, std::string help) {
  return ParamSpec{std::move(key), ParamType::integer, false, ParamValue(def), lo, hi, 0, {}, std::move(help)};
}

// An emulated head moves the simulated world's head, so that the cameras on it see where
// the servos point: each goal written over the wire becomes the world head's goal, at the
// speed the servo was given (0: its fastest, which the world caps at the head's limit).
std::function<void(mocks::DxlBusEmulator&)> link_to_world(mocks::SimWorld& world,
                                                            const drivers::DynamixelPanTiltConfig& c) {
  return [&world, c](mocks::DxlBusEmulator& bus) {
    const auto* goal = c.model->item("goal_position");
    const auto* speed = c.model->item("moving_speed") ? c.model->item("moving_speed") : c.model->item("profile_velocity");
    bus.on_write = [&world, &bus, c, goal, speed](std::uint8_t id, std::string_view item, std::int64_t, hal::Timestamp at) {
      if (item != "goal_position" || (id != c.pan.id && id != c.tilt.id)) return;
      auto head_angle = [&](const drivers::DynamixelAxis& axis) {
        return axis.direction * (dxl::to_si(*goal, bus.read_item(axis.id, "goal_position")) - axis.zero_rad);
      };
      const double rate = speed ? dxl::to_si(*speed, bus.read_item(id, speed->name)) : 0.0;
      world.command_head(at, head_angle(c.pan), head_angle(c.tilt), rate);
    };
  };
}

}  // namespace

void add_dynamixel_backends(Registry& r) {
  r.add_backend(
      {hal::DeviceKind::pan_tilt,
       "dynamixel",
       {ParamSpec{"port", ParamType::string, true, std::nullopt, std::nullopt, std::nullopt, 0, {},
                  "the servos' line: a serial port (/dev/ttyUSB0, /dev/serial/by-id/...), a USB adapter by "
                  "identity (usb:0403:6014[:SERIAL]), or \"emulator:AX-12A:1,AX-12A:2\""},
        integer_key("baud", 1'000'000, 9600, 4'500'000, "line rate, bits per second"),
        integer_key("protocol", 1, 1, 2, "Dynamixel protocol: 1 (AX, MX) or 2 (X series, MX 2.0)"),
        ParamSpec{"model", ParamType::string, false, ParamValue(std::string("AX-12A")), std::nullopt, std::nullopt, 0,
                  {}, "the servos' model, as `touchline dxl models` lists them"},
        integer_key("pan_id", 1, 0, 252, "the pan servo's ID"),
        integer_key("tilt_id", 2, 0, 252, "the tilt servo's ID"),
        ParamSpec{"pan_zero_deg", ParamType::number, false, std::nullopt, 0.0, 360.0, 0, {},
                  "the pan servo's angle that looks straight ahead (default: the middle of its range)"},
        ParamSpec{"tilt_zero_deg", ParamType::number, false, std::nullopt, 0.0, 360.0, 0, {},
                  "the tilt servo's angle that looks level (default: the middle of its range)"},
        integer_key("pan_direction", 1, -1, 1, "+1 when a larger servo angle turns the head left, -1 when right"),
        integer_key("tilt_direction", 1, -1, 1, "+1 when a larger servo angle tilts the head up, -1 when down"),
        optional_number("latency_us", 1500.0, 0.0, 50'000.0,
                        "allowance beyond wire time and return delay (USB adapter latency)"),
        optional_number("recovery_backoff_ms", 500.0, 0.0, 60'000.0, "wait after an overload before re-enabling"),
        ParamSpec{"trace", ParamType::boolean, false, ParamValue(false), std::nullopt, std::nullopt, 0, {},
                  "print every packet on stderr (TX/RX and the bytes)"}},
       false,
       [](const DeviceSpec& spec, BuildContext& ctx) -> std::unique_ptr<hal::Device> {
         const auto& role = spec.role_params;
         const auto& p = spec.backend_params;
         drivers::DynamixelPanTiltConfig c;
         c.protocol = protocol_of(p);
         c.model = dxl::find_model(p.string("model"), c.protocol);
         const double middle = middle_rad(*c.model);
         c.pan = {static_cast<std::uint8_t>(p.integer("pan_id")),
                  p.has("pan_zero_deg") ? hal::deg_to_rad(p.number("pan_zero_deg")) : middle,
                  static_cast<int>(p.integer("pan_direction"))};
         c.tilt = {static_cast<std::uint8_t>(p.integer("tilt_id")),
                   p.has("tilt_zero_deg") ? hal::deg_to_rad(p.number("tilt_zero_deg")) : middle,
                   static_cast<int>(p.integer("tilt_direction"))};
         c.limits = {hal::deg_to_rad(role.number("pan_min_deg")), hal::deg_to_rad(role.number("pan_max_deg")),
                     hal::deg_to_rad(role.number("tilt_min_deg")), hal::deg_to_rad(role.number("tilt_max_deg")),
                     hal::deg_to_rad(role.number("max_speed_deg_s"))};
         c.latency_allowance = std::chrono::microseconds(std::llround(p.number("latency_us")));
         c.recovery_backoff = std::chrono::milliseconds(std::llround(p.number("recovery_backoff_ms")));
         if (p.boolean("trace")) {
           c.trace = [](dxl::TraceDirection d, std::span<const std::uint8_t> bytes) {
             std::array<char, 3200> line{};
             const auto text = dxl::format_trace_line(d, bytes, line);
             std::fprintf(stderr, "%.*s\n", static_cast<int>(text.size()), text.data());
           };
         }
         DynamixelLine line{p.string("port"), static_cast<std::uint32_t>(p.integer("baud")), c.protocol, &ctx.clock,
                            nullptr, {}};
         if (ctx.world != nullptr && is_emulator_port(line.port)) line.on_emulator = link_to_world(*ctx.world, c);
         return std::make_unique<drivers::DynamixelPanTilt>(
             spec.role, [line] { return open_dynamixel_line(line); }, std::move(c));
       },
       "two Dynamixel servos in joint mode over a serial line or the bus emulator",
       [](const DeviceSpec& spec, const ProblemReport& report) {
         const auto& p = spec.backend_params;
         const auto protocol = protocol_of(p);
         const auto* model = dxl::find_model(p.string("model"), protocol);
         if (model == nullptr) {
           std::string known;
           for (const auto* m : dxl::all_models()) {
             if (m->protocol() == protocol) known += (known.empty() ? "" : ", ") + m->name();
           }
           report("model", "is not a protocol " + std::string(dxl::to_string(protocol)) + " model touchline knows (" +
                               known + ")");
         }
         if (p.integer("pan_id") == p.integer("tilt_id")) report("tilt_id", "must differ from pan_id");
         if (p.integer("pan_direction") == 0) report("pan_direction", "must be +1 or -1");
         if (p.integer("tilt_direction") == 0) report("tilt_direction", "must be +1 or -1");
         check_usb_name(spec, "port", report);
         const auto& port = p.string("port");
         if (is_emulator_port(port)) {
           auto servos = mocks::parse_servo_list(std::string_view(port).substr(kEmulatorPrefix.size()));
           if (!servos) {
             report("port", std::string(servos.error().message()));
             return;
           }
           for (const char* key : {"pan_id", "tilt_id"}) {
             const auto id = p.integer(key);
             const bool there = std::any_of(servos->begin(), servos->end(), [&](const auto& s) { return s.id == id; });
             if (!there) report("port", "has no servo with the " + std::string(key) + " " + std::to_string(id));
           }
           for (const auto& s : *servos) {
             if (model != nullptr && dxl::find_model(s.model, protocol) != model) {
               report("port", "emulates a " + s.model + " as ID " + std::to_string(s.id) + ", the board's model is " +
                                  model->name());
             }
           }
         }
       },
       [](const DeviceSpec& spec) { return is_emulator_port(spec.backend_params.string("port")); }});
}

}  // namespace touchline::boards
