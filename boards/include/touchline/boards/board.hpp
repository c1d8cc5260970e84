#pragma once
// A board file, validated and resolved: every value typed, every default filled in, every
// device bound to a backend the registry knows. Built only by load_board().

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "touchline/boards/schema.hpp"
#include "touchline/control/route.hpp"
#include "touchline/field/field.hpp"
#include "touchline/hal/device.hpp"

namespace touchline::boards {

class Registry;

struct FieldSpec {
  std::string file;
  std::string name;
  double length_m = 0.0;  // the area the robot moves in: the field and its border
  double width_m = 0.0;
  field::Field model;
};

struct TaskSpec {
  std::string name;
  std::uint32_t divisor = 1;
  std::uint32_t offset = 0;
  std::int64_t budget_us = 0;       // declared execution time; 0 = none declared
  std::string overrun = "skip";     // skip or stop
  std::string thread = "tick";      // tick or own
  std::int64_t inject_exec_us = 0;  // virtual time only: the execution time to assume
  SourcePosition position;
};

struct DeviceSpec {
  std::string role;        // "drive", "pan_tilt"
  hal::DeviceKind kind = hal::DeviceKind::wheel_drive;
  std::string backend;     // "sim", ...
  std::string board_backend;  // the backend the file named (differs when --sim switched it)
  ParamSet role_params;    // keys every backend of the role shares (geometry, limits)
  ParamSet backend_params; // keys of the chosen backend
  SourcePosition position;
  bool virtual_time = false;  // runs on the executive's virtual clock (sim, or a driver on an emulator)
};

struct Board {
  std::string file;
  std::string name;
  std::string description;
  FieldSpec field;

  std::int64_t base_period_us = 5000;
  std::vector<TaskSpec> tasks;  // by name (TOML tables are unordered; toml++ sorts them)

  ParamSet localization;  // [localization]
  ParamSet motion;        // [motion]
  control::Route route;   // [motion] path or path_file, with [motion] loop
  ParamSet strategy;      // [strategy]
  ParamSet head;          // [head]: the head task's behaviour
  ParamSet vision;        // [vision]: the camera task's colour table and features
  ParamSet world;         // [world]; defaults only when no device is simulated
  ParamSet run;           // [run]
  std::map<std::string, DeviceSpec> devices;  // by role
  const Registry* registry = nullptr;          // that validated it, and builds its devices

  bool all_simulated() const;
  const DeviceSpec* device(const std::string& role) const;
  const TaskSpec* task(const std::string& name) const;
};

struct LoadOptions {
  // Roles to switch to their `sim` backend (the --sim option).
  std::vector<std::string> simulate;
  // The roles and backends to validate against; nullptr: Registry::builtin().
  const Registry* registry = nullptr;
};

// Loads, validates and resolves a board file and the field it names. Throws BoardError
// with every problem found (file, line, column, message, hint).
Board load_board(const std::filesystem::path& file, const LoadOptions& options = {});

// Loads and validates a field file on its own. Throws BoardError with every problem.
field::Field load_field(const std::filesystem::path& file);
// What a field holds, a few lines for people (`touchline check-field`).
std::string describe_field(const field::Field& field);

// The resolved board as TOML text, defaults marked, for `touchline check-board`.
std::string describe_board(const Board& board);

}  // namespace touchline::boards
