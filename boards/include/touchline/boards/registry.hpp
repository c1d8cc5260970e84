#pragma once
// Which roles a board may name, and which backends can fill each kind of device. The
// registry maps a backend's name to its schema and its factory; it is the only place
// (with src/builtin_backends.cpp, which fills it) that names concrete backends.
//
// To add a backend: write it in drivers/ or mocks/, then register it in
// src/builtin_backends.cpp with its parameters and a factory.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "touchline/boards/board.hpp"
#include "touchline/boards/schema.hpp"
#include "touchline/hal/clock.hpp"
#include "touchline/hal/device.hpp"

namespace touchline::mocks {
class SimWorld;
}

namespace touchline::boards {

// What a factory may use to build its device.
struct BuildContext {
  const hal::Clock& clock;
  mocks::SimWorld* world = nullptr;    // set when the board simulates any device
  const field::Field* field = nullptr;  // the board's field
  const Board* board = nullptr;         // the whole board, for cross-device facts
};

using DeviceFactory = std::function<std::unique_ptr<hal::Device>(const DeviceSpec&, BuildContext&)>;
// Checks across a device's keys after each key was validated on its own (min < max, one
// position per channel); reports each problem with the key it is about.
using ProblemReport = std::function<void(const std::string& key, const std::string& message)>;
using DeviceCheck = std::function<void(const DeviceSpec&, const ProblemReport&)>;

// For a key that names a device node: a "usb:..." value must be a well-formed
// usb:VVVV:PPPP[:SERIAL] (the problem says which part is wrong); paths pass.
void check_usb_name(const DeviceSpec& spec, const std::string& key, const ProblemReport& report);

struct RoleSpec {
  std::string role;
  hal::DeviceKind kind;
  bool required = false;
  std::vector<ParamSpec> params;  // shared by every backend of the role
  std::string help;
  DeviceCheck check;              // optional
};

struct BackendSpec {
  hal::DeviceKind kind;
  std::string name;
  std::vector<ParamSpec> params;
  bool simulated = false;  // reads the simulated world; runs in virtual time
  DeviceFactory make;
  std::string help;
  DeviceCheck check;  // optional
  // For a real backend: whether this device, as configured, can run in virtual time (a
  // driver talking to an in-process emulator). Optional; absent means no.
  std::function<bool(const DeviceSpec&)> runs_in_virtual_time = nullptr;
};

class Registry {
 public:
  void add_role(RoleSpec role);
  void add_backend(BackendSpec backend);

  const RoleSpec* role(const std::string& name) const;
  const BackendSpec* backend(hal::DeviceKind kind, const std::string& name) const;
  std::vector<std::string> role_names() const;
  std::vector<std::string> backend_names(hal::DeviceKind kind) const;
  const std::vector<RoleSpec>& roles() const { return roles_; }
  const std::vector<BackendSpec>& backends() const { return backends_; }

  // The roles and backends built into touchline.
  static const Registry& builtin();

 private:
  std::vector<RoleSpec> roles_;
  std::vector<BackendSpec> backends_;
};

}  // namespace touchline::boards
