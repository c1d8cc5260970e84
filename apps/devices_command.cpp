// `touchline devices`: USB discovery from the command line (drivers/usb_discovery.hpp).

#include "devices_command.hpp"

#include "device_access.hpp"
#include "exit_status.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <variant>
#include <vector>

#include "touchline/boards/board.hpp"
#include "touchline/drivers/usb_discovery.hpp"

namespace touchline::apps {

namespace drivers = touchline::drivers;
namespace fs = std::filesystem;

namespace {

// One board key that names a device: `port = "usb:0403:6014"`, `device = "/dev/video0"`.
struct Requirement {
  std::string role, key, value;
  int line = 0;
  std::string satisfied_by;  // the device's sysfs name, when one satisfies it
  std::string reason;        // what was found: the node, or why nothing satisfies it
  bool satisfied = false;
};

// The hid backend names its devices "hid:VVVV:PPPP[:SERIAL]" (drivers/hid_device.hpp);
// for a USB HID device that is the same identity, with a hidraw node.
bool is_hid_name(const std::string& value) { return value.rfind("hid:", 0) == 0; }

// A GPIO chip by its kernel name ("gpiochip0", as libgpiod takes it): the node /dev/gpiochip0.
bool is_gpiochip_name(const std::string& value) {
  return value.size() > 8 && value.rfind("gpiochip", 0) == 0 &&
         value.find_first_not_of("0123456789", 8) == std::string::npos;
}

bool names_a_device(const std::string& value) {
  return drivers::is_usb_name(value) || is_hid_name(value) || value.rfind("/dev/", 0) == 0 || is_gpiochip_name(value);
}

// The first node the user may not read and write, with why and what fixes it.
template <class Nodes>
std::optional<std::string> first_access_problem(const Nodes& nodes) {
  for (const auto& n : nodes) {
    if (auto problem = node_access_problem(n)) return problem;
  }
  return std::nullopt;
}

std::vector<Requirement> requirements_of(const boards::Board& board) {
  std::vector<Requirement> out;
  for (const auto& [role, spec] : board.devices) {
    for (const auto& [key, entry] : spec.backend_params.entries()) {
      const auto* text = std::get_if<std::string>(&entry.value);
      if (text == nullptr || !names_a_device(*text)) continue;
      out.push_back({role, key, *text, entry.position.line, {}, {}, false});
    }
  }
  return out;
}

std::string join_nodes(const drivers::UsbDevice& d) {
  std::string s;
  for (const auto& n : d.nodes) s += (s.empty() ? "" : ", ") + n.path;
  return s.empty() ? "no node" : s;
}

void judge(Requirement& r, const std::vector<drivers::UsbDevice>& devices) {
  if (drivers::is_usb_name(r.value) || is_hid_name(r.value)) {
    const bool hid = is_hid_name(r.value);
    auto name = drivers::parse_usb_name(hid ? "usb:" + r.value.substr(4) : r.value);
    if (!name) {
      r.reason = std::string(name.error().message());
      return;
    }
    std::vector<const drivers::UsbDevice*> matching;
    for (const auto& d : devices) {
      if (d.matches(*name)) matching.push_back(&d);
    }
    if (matching.empty()) {
      r.reason = "no connected USB device is " + r.value;
      if (hid) r.reason += " (a HID device on another bus, such as uhid or Bluetooth, is not listed here)";
    } else if (matching.size() > 1) {
      r.reason = std::to_string(matching.size()) + " devices match (";
      for (std::size_t i = 0; i < matching.size(); ++i) {
        r.reason += (i ? ", " : "") + matching[i]->sysfs_name + " serial " +
                    (matching[i]->serial.empty() ? "(none)" : matching[i]->serial);
      }
      r.reason += "): add the serial, usb:VVVV:PPPP:SERIAL";
    } else if (hid && std::none_of(matching.front()->nodes.begin(), matching.front()->nodes.end(),
                                   [](const drivers::UsbNode& n) { return n.kind == drivers::UsbNodeKind::hidraw; })) {
      r.satisfied_by = matching.front()->sysfs_name;
      r.reason = "the device is there but has no hidraw node (is hid_generic loaded?)";
    } else if (matching.front()->nodes.empty()) {
      r.satisfied_by = matching.front()->sysfs_name;
      r.reason = "the device is there but has no node (is its driver loaded?)";
    } else {
      r.satisfied_by = matching.front()->sysfs_name;
      std::vector<std::string> nodes;
      for (const auto& n : matching.front()->nodes) nodes.push_back(n.path);
      const auto problem = first_access_problem(nodes);
      r.satisfied = !problem;
      r.reason = problem ? *problem : join_nodes(*matching.front());
    }
    return;
  }
  const std::string path = is_gpiochip_name(r.value) ? "/dev/" + r.value : r.value;
  std::error_code ec;
  const fs::path real = fs::canonical(path, ec);
  if (ec) {
    r.reason = path + " does not exist (" + ec.message() + ")";
    return;
  }
  if (auto problem = node_access_problem(path)) {
    r.reason = *problem;
    return;
  }
  for (const auto& d : devices) {
    for (const auto& n : d.nodes) {
      std::error_code ec2;
      if (fs::canonical(n.path, ec2) == real) {
        r.satisfied = true;
        r.satisfied_by = d.sysfs_name;
        r.reason = real.string();
        return;
      }
    }
  }
  r.satisfied = true;
  r.reason = real.string() + " exists, and is not a node of a connected USB device (an on-board port?)";
}

}  // namespace

CLI::App* add_devices_command(CLI::App& app, DevicesArgs& a) {
  auto* devices = app.add_subcommand(
      "devices", "List the connected USB devices (ids, serials, nodes); with --board, which board entries they satisfy");
  devices->add_option("--board", a.board_file, "A board file: check its usb: names and /dev paths against the devices")
      ->check(CLI::ExistingFile);
  return devices;
}

int run_devices_command(const DevicesArgs& a) {
  auto backend = drivers::make_libusb_backend();
  drivers::UsbDiscovery discovery(*backend);
  auto devices = discovery.devices();
  if (!devices) {
    std::cerr << "touchline: cannot list USB devices: " << devices.error().message() << '\n';
    return kFailure;
  }
  std::vector<Requirement> needs;
  std::string board_file;
  if (!a.board_file.empty()) {
    const auto board = boards::load_board(a.board_file);
    board_file = a.board_file;
    needs = requirements_of(board);
    for (auto& r : needs) judge(r, *devices);
  }

  if (devices->empty()) {
    std::printf("no USB devices connected (libusb lists none besides the root hubs)\n");
  } else {
    std::printf("%zu USB device%s connected:\n", devices->size(), devices->size() == 1 ? "" : "s");
  }
  for (const auto& d : *devices) {
    std::printf("%s  %-8s serial %-16s %s%s%s\n", d.id_text().c_str(), d.sysfs_name.c_str(),
                d.serial.empty() ? "(none)" : d.serial.c_str(), d.manufacturer.c_str(),
                d.manufacturer.empty() || d.product_name.empty() ? "" : " / ", d.product_name.c_str());
    std::printf("    %s\n", d.sysfs_path.c_str());
    for (const auto& n : d.nodes) {
      std::printf("    %-14s %s\n", n.path.c_str(), std::string(drivers::to_string(n.kind)).c_str());
    }
    for (const auto& r : needs) {
      if (r.satisfied_by == d.sysfs_name && r.satisfied) {
        std::printf("    satisfies [devices.%s] %s = \"%s\"\n", r.role.c_str(), r.key.c_str(), r.value.c_str());
      }
    }
  }
  if (board_file.empty()) return kOk;

  int unsatisfied = 0;
  std::printf("board %s: %zu device entr%s\n", board_file.c_str(), needs.size(), needs.size() == 1 ? "y" : "ies");
  for (const auto& r : needs) {
    std::printf("  %s:%d [devices.%s] %s = \"%s\": %s: %s\n", board_file.c_str(), r.line, r.role.c_str(),
                r.key.c_str(), r.value.c_str(), r.satisfied ? "ok" : "NOT SATISFIED", r.reason.c_str());
    if (!r.satisfied) ++unsatisfied;
  }
  if (unsatisfied > 0) {
    std::printf("%d board entr%s not satisfied\n", unsatisfied, unsatisfied == 1 ? "y is" : "ies are");
    return kFailure;
  }
  return kOk;
}

}  // namespace touchline::apps
