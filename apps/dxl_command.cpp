// `touchline dxl`: find, read and write Dynamixel servos, and emulate a bus of them.

#include "dxl_command.hpp"

#include "exit_status.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <thread>

#include "touchline/boards/diagnostics.hpp"
#include "touchline/boards/dynamixel_line.hpp"
#include "touchline/dynamixel/bus.hpp"
#include "touchline/dynamixel/control_table.hpp"
#include "touchline/mocks/dxl_bus_emulator.hpp"
#include "touchline/mocks/dxl_emulator_transport.hpp"
#include "touchline/mocks/dxl_pty_emulator.hpp"

namespace touchline::apps {

namespace dxl = dynamixel;

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

void print_trace(dxl::TraceDirection d, std::span<const std::uint8_t> bytes) {
  std::array<char, 3200> line{};
  const auto text = dxl::format_trace_line(d, bytes, line);
  std::fprintf(stderr, "%.*s\n", static_cast<int>(text.size()), text.data());
}

dxl::Protocol protocol_of(int p) { return p == 2 ? dxl::Protocol::v2 : dxl::Protocol::v1; }

struct Opened {
  std::unique_ptr<hal::ByteTransport> line;
  std::unique_ptr<dxl::DynamixelBus> bus;
};

// Opens the port for one protocol; prints the serial port's set-up notes.
bool open_bus(const DxlArgs& a, dxl::Protocol protocol, Opened& out) {
  std::vector<std::string> warnings;
  boards::DynamixelLine spec{a.port, a.baud, protocol, nullptr, &warnings, {}};
  auto line = boards::open_dynamixel_line(spec);
  for (const auto& w : warnings) std::cerr << "touchline: warning: " << w << '\n';
  if (!line) {
    std::cerr << "touchline: " << line.error().message() << '\n';
    return false;
  }
  out.line = std::move(*line);
  dxl::BusOptions o;
  o.protocol = protocol;
  o.name = a.port;
  o.latency_allowance = std::chrono::microseconds(a.latency_us);
  if (a.trace) o.trace = print_trace;
  out.bus = std::make_unique<dxl::DynamixelBus>(*out.line, o);
  return true;
}

bool emulator_speaks(const DxlArgs& a, dxl::Protocol p) {
  auto servos = mocks::parse_servo_list(std::string_view(a.port).substr(std::string_view("emulator:").size()));
  if (!servos) return true;  // let the open report it
  return std::all_of(servos->begin(), servos->end(), [p](const auto& s) { return dxl::find_model(s.model, p) != nullptr; });
}

std::string model_name(std::uint16_t number, dxl::Protocol p) {
  const auto* m = dxl::find_model_by_number(number, p);
  return m ? m->name() : "unknown model";
}

int scan(const DxlArgs& a) {
  std::vector<dxl::Protocol> protocols;
  if (a.protocol == 0 || a.protocol == 1) protocols.push_back(dxl::Protocol::v1);
  if (a.protocol == 0 || a.protocol == 2) protocols.push_back(dxl::Protocol::v2);
  int found = 0;
  for (const auto p : protocols) {
    Opened o;
    // An emulated bus speaks one protocol: scanning both, the other is skipped.
    if (protocols.size() > 1 && boards::is_emulator_port(a.port) && !emulator_speaks(a, p)) continue;
    if (!open_bus(a, p, o)) return kFailure;
    const int last = p == dxl::Protocol::v1 ? 253 : 252;
    const bool tty = isatty(fileno(stderr)) != 0;
    for (int id = a.first_id; id <= std::min(a.last_id, last); ++id) {
      if (tty) std::fprintf(stderr, "\rprotocol %s at %u baud: ID %3d", dxl::to_string(p).data(), a.baud, id);
      auto ping = o.bus->ping(static_cast<std::uint8_t>(id));
      if (!ping) {
        if (ping.error().code() == hal::ErrorCode::disconnected) {
          if (tty) std::fputc('\n', stderr);
          std::cerr << "touchline: " << ping.error().message() << '\n';
          return kFailure;
        }
        continue;
      }
      if (tty) std::fprintf(stderr, "\r%40s\r", "");
      std::printf("ID %3u  %-12s model %5u  firmware %3u  protocol %s  %u baud\n", ping->id,
                  model_name(ping->model_number, p).c_str(), ping->model_number, ping->firmware,
                  dxl::to_string(p).data(), a.baud);
      std::fflush(stdout);
      ++found;
    }
    if (tty) std::fprintf(stderr, "\r%40s\r", "");
  }
  if (found == 0) {
    std::cerr << "touchline: no servo answered on " << a.port << " at " << a.baud
              << " baud (try another --baud or --protocol; is the servos' power on?)\n";
    return kFailure;
  }
  return kOk;
}

// The servo's model: from its ping, unless --model names it.
const dxl::ModelInfo* resolve_model(const DxlArgs& a, dxl::DynamixelBus& bus, dxl::Protocol p) {
  if (!a.model.empty()) {
    const auto* m = dxl::find_model(a.model, p);
    if (m == nullptr) std::cerr << "touchline: no protocol " << dxl::to_string(p) << " model '" << a.model << "'\n";
    return m;
  }
  auto ping = bus.ping(static_cast<std::uint8_t>(a.id));
  if (!ping) {
    std::cerr << "touchline: " << ping.error().message() << '\n';
    return nullptr;
  }
  const auto* m = dxl::find_model_by_number(ping->model_number, p);
  if (m == nullptr) {
    std::cerr << "touchline: ID " << a.id << " is model number " << ping->model_number
              << ", which touchline has no control table for (give --model)\n";
  }
  return m;
}

const dxl::ControlItem* resolve_item(const dxl::ModelInfo& m, const std::string& name) {
  const auto* item = m.item(name);
  if (item == nullptr) {
    std::vector<std::string> names;
    for (const auto& i : m.items()) names.push_back(i.name);
    const std::string near = boards::nearest_match(name, names);
    std::cerr << "touchline: the " << m.name() << " has no item '" << name << "'";
    if (!near.empty()) std::cerr << "; did you mean '" << near << "'?";
    std::cerr << "\n(`touchline dxl items --model " << m.name() << "` lists them)\n";
  }
  return item;
}

void print_value(const dxl::ControlItem& item, std::int64_t raw) {
  if (item.unit == dxl::Unit::raw) {
    std::printf("%s = %lld\n", item.name.c_str(), static_cast<long long>(raw));
  } else {
    std::printf("%s = %.6g %s (raw %lld)\n", item.name.c_str(), dxl::to_si(item, raw),
                std::string(dxl::to_string(item.unit)).c_str(), static_cast<long long>(raw));
  }
}

int read_or_write(const DxlArgs& a, bool write) {
  const auto p = protocol_of(a.protocol == 0 ? 1 : a.protocol);
  Opened o;
  if (!open_bus(a, p, o)) return kFailure;
  const auto* model = resolve_model(a, *o.bus, p);
  if (model == nullptr) return kFailure;
  const auto* item = resolve_item(*model, a.item);
  if (item == nullptr) return kUsage;
  if (write) {
    std::int64_t raw = 0;
    if (a.raw || item->unit == dxl::Unit::raw) {
      raw = std::llround(a.value);
    } else {
      auto r = dxl::to_raw(*item, a.value);
      if (!r) {
        std::cerr << "touchline: " << r.error().message() << '\n';
        return kUsage;
      }
      raw = *r;
    }
    if (auto w = o.bus->write_item(static_cast<std::uint8_t>(a.id), *item, raw); !w) {
      std::cerr << "touchline: " << w.error().message() << '\n';
      return w.error().code() == hal::ErrorCode::invalid_argument ? kUsage : kFailure;
    }
  }
  auto v = o.bus->read_item(static_cast<std::uint8_t>(a.id), *item);
  if (!v) {
    std::cerr << "touchline: " << v.error().message() << '\n';
    return kFailure;
  }
  print_value(*item, *v);
  return kOk;
}

int emulate(const DxlArgs& a) {
  auto servos = mocks::parse_servo_list(a.models);
  if (!servos) {
    std::cerr << "touchline: --models: " << servos.error().message() << '\n';
    return kUsage;
  }
  std::unique_ptr<mocks::DxlBusEmulator> bus;
  try {
    bus = std::make_unique<mocks::DxlBusEmulator>(protocol_of(a.protocol == 0 ? 1 : a.protocol), *servos, a.baud);
  } catch (const std::invalid_argument& e) {
    std::cerr << "touchline: " << e.what() << '\n';
    return kUsage;
  }
  auto pty = mocks::PtyEmulator::start(std::move(bus), a.link);
  if (!pty) {
    std::cerr << "touchline: " << pty.error().message() << '\n';
    return kFailure;
  }
  std::printf("%s\n", (a.link.empty() ? (*pty)->path() : a.link).c_str());
  std::fflush(stdout);
  std::fprintf(stderr, "emulating %zu servo(s), protocol %d, %u baud on %s; Ctrl-C stops\n", servos->size(),
               a.protocol == 0 ? 1 : a.protocol, a.baud, (*pty)->path().c_str());
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(a.seconds);
  while (!g_stop.load() && (a.seconds <= 0.0 || std::chrono::steady_clock::now() < until)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  (*pty)->stop();
  return kOk;
}
}  // namespace

void add_dxl_commands(CLI::App& app, DxlArgs& a, DxlCommands& cmds) {
  auto* dxl_cmd = app.add_subcommand("dxl", "Dynamixel servos: scan a bus, read or write an item, emulate a bus");
  dxl_cmd->require_subcommand(1);
  auto common = [&a](CLI::App* c, bool port) {
    if (port) {
      c->add_option("--port", a.port, "Serial port (/dev/ttyUSB0, usb:VVVV:PPPP[:SERIAL]) or emulator:MODEL:ID,... for a bus in this process")
          ->required();
    }
    c->add_option("--baud", a.baud, "Line rate in bits per second")->capture_default_str();
    c->add_flag("--trace", a.trace, "Print every packet on stderr: TX or RX, then its bytes in hex");
    c->add_option("--latency-us", a.latency_us, "Wait this much beyond wire time and return delay")
        ->capture_default_str();
  };
  cmds.scan = dxl_cmd->add_subcommand("scan", "List the servos that answer: ID, model, firmware");
  common(cmds.scan, true);
  cmds.scan->add_option("--protocol", a.protocol, "1 or 2 (default: both)")->check(CLI::Range(1, 2));
  cmds.scan->add_option("--first-id", a.first_id, "First ID to ping")->capture_default_str()->check(CLI::Range(0, 253));
  cmds.scan->add_option("--last-id", a.last_id, "Last ID to ping")->capture_default_str()->check(CLI::Range(0, 253));
  for (auto** c : {&cmds.read, &cmds.write}) {
    const bool w = c == &cmds.write;
    *c = dxl_cmd->add_subcommand(w ? "write" : "read",
                                 w ? "Write a control-table item by name (in SI units unless --raw), then read it back"
                                   : "Read a control-table item by name");
    common(*c, true);
    (*c)->add_option("--protocol", a.protocol, "1 or 2")->capture_default_str()->check(CLI::Range(1, 2));
    (*c)->add_option("--id", a.id, "The servo's ID")->required()->check(CLI::Range(0, 252));
    (*c)->add_option("--item", a.item, "Item name, e.g. present_position, goal_position, torque_enable")->required();
    (*c)->add_option("--model", a.model, "The servo's model (default: from its ping)");
    if (w) {
      (*c)->add_option("--value", a.value, "The value: radians, rad/s, volts... as the item's unit, or counts")
          ->required();
      (*c)->add_flag("--raw", a.raw, "The value is in the servo's own counts");
    }
  }
  cmds.emulate = dxl_cmd->add_subcommand("emulate", "Serve an emulated bus of servos on a pseudo-terminal");
  cmds.emulate->add_option("--models", a.models, "Servos, e.g. AX-12A:1,AX-12A:2")->required();
  cmds.emulate->add_option("--protocol", a.protocol, "1 or 2")->capture_default_str()->check(CLI::Range(1, 2));
  cmds.emulate->add_option("--baud", a.baud, "Line rate (for the replies' wire time)")->capture_default_str();
  cmds.emulate->add_option("--link", a.link, "Also make this symlink to the pseudo-terminal, e.g. /tmp/ttyDXL");
  cmds.emulate->add_option("--seconds", a.seconds, "Stop after this long (default: until Ctrl-C)");
  cmds.models = dxl_cmd->add_subcommand("models", "List the servo models touchline has control tables for");
  cmds.items = dxl_cmd->add_subcommand("items", "List a model's control table: items, addresses, sizes, units");
  cmds.items->add_option("--model", a.model, "The model, e.g. AX-12A")->required();
  cmds.items->add_option("--protocol", a.protocol, "1 or 2 (for MX-28, which has both)")->check(CLI::Range(1, 2));
}

int run_dxl_command(const DxlArgs& a, const DxlCommands& cmds) {
  if (cmds.scan && *cmds.scan) return scan(a);
  if (cmds.read && *cmds.read) return read_or_write(a, false);
  if (cmds.write && *cmds.write) return read_or_write(a, true);
  if (cmds.emulate && *cmds.emulate) return emulate(a);
  if (cmds.items && *cmds.items) {
    const dxl::ModelInfo* m = nullptr;
    for (const auto p : {dxl::Protocol::v1, dxl::Protocol::v2}) {
      if (m == nullptr && (a.protocol == 0 || protocol_of(a.protocol) == p)) m = dxl::find_model(a.model, p);
    }
    if (m == nullptr) {
      std::cerr << "touchline: no model '" << a.model << "' (`touchline dxl models` lists them)\n";
      return kUsage;
    }
    std::printf("%s, protocol %s, model number %u\n%-26s %7s %4s %-6s %-6s %s\n", m->name().c_str(),
                dxl::to_string(m->protocol()).data(), m->model_number(), "item", "address", "size", "access", "area",
                "unit");
    for (const auto& i : m->items()) {
      std::printf("%-26s %7u %4u %-6s %-6s %s\n", i.name.c_str(), i.address, i.size,
                  i.access == dxl::Access::read ? "R" : "RW", i.eeprom ? "EEPROM" : "RAM",
                  std::string(dxl::to_string(i.unit)).c_str());
    }
    return kOk;
  }
  if (cmds.models && *cmds.models) {
    for (const auto* m : dxl::all_models()) {
      std::printf("%-12s protocol %s  model number %5u  %zu items\n", m->name().c_str(),
                  dxl::to_string(m->protocol()).data(), m->model_number(), m->items().size());
    }
    return kOk;
  }
  return kUsage;
}

bool dxl_command_chosen(const DxlCommands& cmds) {
  for (const auto* c : {cmds.scan, cmds.read, cmds.write, cmds.emulate, cmds.models, cmds.items}) {
    if (c != nullptr && *c) return true;
  }
  return false;
}

}  // namespace touchline::apps
