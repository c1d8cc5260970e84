// Loading a board file: parse, validate every table against its schema, resolve each
// device to a backend, apply --sim, check the tasks' devices, and load the field.

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <set>
#include <sstream>

#include "field_loader.hpp"
#include "toml_schema.hpp"
#include "touchline/boards/localization_config.hpp"
#include "touchline/boards/strategy_config.hpp"
#include "touchline/boards/vision_config.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/drive_geometry.hpp"
#include "touchline/boards/registry.hpp"
#include "touchline/boards/robot.hpp"
#include "touchline/boards/route_file.hpp"

namespace touchline::boards {
namespace {

const std::vector<std::string> kTopLevelTables = {"board",  "executive", "localization", "motion", "strategy",
                                                  "head",   "vision",    "world",        "run",    "devices"};

const std::vector<ParamSpec>& board_keys() {
  static const std::vector<ParamSpec> keys = {
      required_string("name", "a short name for the robot"),
      optional_string("description", "", "one line about the robot"),
      required_string("field", "a field under fields/ beside the board (\"ballblaster\"), or a path to a .toml file"),
  };
  return keys;
}

const std::vector<ParamSpec>& task_keys() {
  static const std::vector<ParamSpec> keys = {
      required_integer("divisor", 1, 100000, "the task runs every `divisor` base periods"),
      optional_integer("offset", 0, 0, 99999, "... at ticks where tick % divisor == offset"),
      optional_integer("budget_us", 0, 0, 10'000'000, "declared execution time, microseconds (0: none)"),
      optional_string("overrun", "skip", "on a missed deadline: skip the next release, or stop the robot",
                      {"skip", "stop"}),
      optional_string("thread", "tick", "on the real clock, run in the tick thread or in a thread of its own",
                      {"tick", "own"}),
      optional_integer("inject_exec_us", 0, 0, 100'000'000,
                       "virtual time only: the execution time to assume, to test overrun policies"),
  };
  return keys;
}

const std::vector<ParamSpec>& head_keys() {
  static const std::vector<ParamSpec> keys = {
      optional_string("mode", "sweep",
                      "the head task without a strategy: sweep (across 80% of the pan range and back, without "
                      "stopping), landmark_search (AVBSLS 3.2: steps, still looks, a cut landmark re-centred) or "
                      "beacons (SAURO sec. 4: toward the field's beacons from the pose the robot acts on)",
                      {"sweep", "landmark_search", "beacons"}),
      optional_number("step_deg", 35.0, 1.0, 180.0, "landmark_search: the pan step, less than the lens's view"),
      optional_number("hold_s", 0.15, 0.0, 10.0,
                      "landmark_search: still at each look this long, and until a frame exposed after the stop"),
      optional_number("tilt_deg", 0.0, -90.0, 90.0, "landmark_search and beacons: the head's tilt"),
  };
  return keys;
}

const std::vector<ParamSpec>& motion_keys() {
  static const std::vector<ParamSpec> keys = {
      ParamSpec{"path", ParamType::point_list, false, std::nullopt, -100.0, 100.0, 0, {},
                "the route: [x, y] waypoints in metres, field frame (or path_file)"},
      ParamSpec{"path_file", ParamType::string, false, std::nullopt, std::nullopt, std::nullopt, 0, {},
                "the route from a CSV file, relative to the board file: x, y[, heading_deg[, stop_s]] a line, "
                "with stops (docs/board-files.md; instead of path)"},
      ParamSpec{"loop", ParamType::boolean, false, ParamValue(true), std::nullopt, std::nullopt, 0, {},
                "drive the route again and again, closing it from its last waypoint to its first; false: once, "
                "then stop and hold on the last waypoint"},
      optional_number("lookahead_m", 0.3, 0.01, 10.0, "pure-pursuit lookahead distance"),
      optional_number("cruise_speed_m_s", 0.3, 0.01, 10.0, "driving speed along the path"),
      optional_number("turn_to_landmarks_deg", 0.0, 0.0, 180.0,
                      "at a stop, turn toward the nearest omni-camera landmark candidate when it is further off the "
                      "heading than this (the SanBot rule, 15; needs an omni_candidates task); 0: never"),
  };
  return keys;
}

const std::vector<ParamSpec>& world_keys() {
  static const std::vector<ParamSpec> keys = {
      ParamSpec{"start", ParamType::number_array, false, ParamValue(std::vector<double>{0.0, 0.0, 0.0}), -1000.0,
                1000.0, 3, {}, "the robot's true start pose [x_m, y_m, theta_deg]"},
      ParamSpec{"ball", ParamType::number_array, false, ParamValue(std::vector<double>{0.0, 0.0}), -100.0, 100.0, 2,
                {}, "the ball's position at the start [x_m, y_m]"},
      optional_number("ball_radius_m", 0.021, 0.005, 0.5, "the ball's radius (a golf ball: 0.021)"),
      optional_number("ball_rolling_decel_m_s2", 0.3, 0.0, 20.0, "rolling friction on the carpet"),
      optional_number("roller_max_turn_deg_s", 1e6, 1.0, 1e6,
                      "a held ball slips out of the roller when the robot turns faster (1e6: never)"),
      optional_number("kidnap_at_s", -1.0, -1.0, 1e6, "carry the robot away at this time (negative: never)"),
      ParamSpec{"kidnap_to", ParamType::number_array, false, ParamValue(std::vector<double>{0.0, 0.0, 0.0}), -1000.0,
                1000.0, 3, {}, "where it is put down [x_m, y_m, theta_deg]"},
      ParamSpec{"other_robots", ParamType::point_list, false, ParamValue(std::vector<Point>{}), -1000.0, 1000.0, 0,
                {}, "other robots standing on the field [[x_m, y_m], ...]: obstacles that sonar sees"},
      optional_number("other_robot_radius_m", 0.09, 0.01, 1.0, "their radius"),
      optional_number("other_robot_height_m", 0.2, 0.01, 2.0, "their height"),
      ParamSpec{"foreign_code", ParamType::string, false, ParamValue(std::string{}), {}, {}, 0, {},
                "a QR code held up in the world, not on the robot's map: the text it encodes (\"\": none)"},
      ParamSpec{"foreign_code_at", ParamType::number_array, false, ParamValue(std::vector<double>{0.0, 0.0, 0.0}),
                -1000.0, 1000.0, 3, {}, "where it is held [x_m, y_m, facing_deg]: the direction its printed side faces"},
      optional_number("foreign_code_size_m", 0.165, 0.02, 2.0, "the side of its module square"),
      optional_number("foreign_code_height_m", 0.15, 0.0, 3.0, "the height of its centre"),
      optional_number("slip_k_m", 0.0005, 0.0, 0.1,
                      "Ball Blaster slip: variance of a wheel's travel per metre rolled, metres"),
      optional_number("slip_std", 0.02, 0.0, 1.0, "relative wheel slip, standard deviation"),
      optional_number("radius_error_std", 0.005, 0.0, 0.5, "relative error of each true wheel radius"),
      optional_number("motor_time_constant_s", 0.05, 0.0, 10.0, "wheel speed lag of the motors"),
      optional_number("motor_free_speed_rad_s", 40.0, 0.1, 1000.0,
                      "wheel speed at full duty, for a drive whose loops run in software (loop = \"pid\")"),
      optional_number("motor_deadband", 0.05, 0.0, 0.9, "share of full duty that does not yet turn a wheel"),
      optional_number("body_radius_m", 0.1, 0.01, 2.0, "the robot's radius, for contact with walls"),
  };
  return keys;
}

const std::vector<ParamSpec>& run_keys() {
  static const std::vector<ParamSpec> keys = {
      optional_number("duration_s", 60.0, 0.001, 86400.0, "match length when --duration is not given"),
  };
  return keys;
}

std::string did_you_mean(const std::string& word, const std::vector<std::string>& candidates) {
  const std::string near = nearest_match(word, candidates);
  if (!near.empty()) return "did you mean '" + near + "'?";
  std::string all;
  for (const auto& c : candidates) all += (all.empty() ? "expected one of: " : ", ") + c;
  return all;
}

class Loader {
 public:
  Loader(const std::filesystem::path& path, const LoadOptions& options)
      : path_(path),
        file_(path.string()),
        options_(options),
        registry_(options.registry ? *options.registry : Registry::builtin()) {}

  Board load() {
    const toml::table root = parse(path_, file_);
    board_.file = file_;
    board_.registry = &registry_;
    check_known_keys(root, kTopLevelTables, file_, "the board file", diags_);

    load_board_table(root);
    load_devices(root);
    apply_simulate_options();
    load_executive(root);
    load_section(root, "localization", localization_keys(), board_.localization, false);
    // The path is needed by the motion task; a board whose strategy drives has none.
    if (board_.task("motion") != nullptr || root.get("motion") != nullptr) {
      load_section(root, "motion", motion_keys(), board_.motion, true);
    }
    if (board_.task("strategy") != nullptr || root.get("strategy") != nullptr) {
      load_section(root, "strategy", strategy_keys(), board_.strategy, true);
    }
    load_section(root, "head", head_keys(), board_.head, false);
    load_section(root, "vision", vision_keys(), board_.vision, false);
    load_section(root, "run", run_keys(), board_.run, false);
    load_world(root);
    diags_.throw_if_any();
    check_world_against_field();
    if (board_.task("motion") != nullptr) load_route();
    if (board_.task("camera") != nullptr) check_vision(board_, diags_);
    check_localization(board_, diags_);
    check_strategy(board_, diags_);
    if (board_.head.string("mode") == "beacons" && board_.field.model.beacons.empty()) {
      diags_.error(board_.file, board_.head.position("mode"),
                   "[head] mode is 'beacons', but the field '" + board_.field.model.name + "' has none",
                   "add [[beacons]] to the field file, or use mode = \"sweep\"");
    }
    diags_.throw_if_any();
    return std::move(board_);
  }

 private:
  toml::table parse(const std::filesystem::path& path, const std::string& file) {
    if (!std::filesystem::is_regular_file(path)) {
      diags_.error(file, {}, "cannot read the file: " +
                                 std::string(std::filesystem::exists(path) ? "it is not a regular file" : "no such file"));
      diags_.throw_if_any();
    }
    try {
      return toml::parse_file(path.string());
    } catch (const toml::parse_error& e) {
      diags_.error(file, position_of(e.source()), "not valid TOML: " + std::string(e.description()));
      diags_.throw_if_any();
    }
    return {};
  }

  SourcePosition pos(const toml::node& n) const { return position_of(n.source()); }

  void load_section(const toml::table& root, const char* key, const std::vector<ParamSpec>& specs, ParamSet& out,
                    bool required) {
    const std::string where = std::string("[") + key + "]";
    const toml::table* t = subtable(root, key, file_, "the board file", diags_);
    if (t == nullptr) {
      if (required && root.get(key) == nullptr) {
        diags_.error(file_, {1, 1}, "the board has no " + where + " table", "add " + where + " with its required keys");
      }
      static const toml::table empty;
      t = &empty;
      if (required) return;
    }
    validate_table(*t, specs, {}, file_, where, diags_, out);
  }

  void load_board_table(const toml::table& root) {
    ParamSet p;
    load_section(root, "board", board_keys(), p, true);
    if (p.has("name")) board_.name = p.string("name");
    if (p.has("description")) board_.description = p.string("description");
    if (p.has("field")) load_field(p.string("field"), p.position("field"));
  }

  void load_field(const std::string& name, SourcePosition where) {
    std::filesystem::path field_path;
    const bool is_path = name.find('/') != std::string::npos || name.ends_with(".toml");
    if (is_path) {
      field_path = path_.parent_path() / name;
    } else {
      field_path = path_.parent_path() / "fields" / (name + ".toml");
    }
    if (!std::filesystem::is_regular_file(field_path)) {
      std::vector<std::string> known;
      const auto dir = path_.parent_path() / "fields";
      std::error_code ec;
      for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
        if (entry.path().extension() == ".toml") known.push_back(entry.path().stem().string());
      }
      std::sort(known.begin(), known.end());
      diags_.error(file_, where, "field '" + name + "' not found (looked for " + field_path.string() + ")",
                   known.empty() ? "" : did_you_mean(name, known));
      return;
    }
    FieldSpec& f = board_.field;
    f.file = field_path.string();
    load_field_file(field_path, diags_, f.model);
    f.name = f.model.name;
    f.length_m = f.model.area_length_m();
    f.width_m = f.model.area_width_m();
  }

  void load_executive(const toml::table& root) {
    const toml::table* t = subtable(root, "executive", file_, "the board file", diags_);
    if (t == nullptr) {
      if (root.get("executive") == nullptr) {
        diags_.error(file_, {1, 1}, "the board has no [executive] table", "add [executive] with base_period_us and tasks");
      }
      return;
    }
    ParamSet p;
    static const std::vector<ParamSpec> keys = {
        required_integer("base_period_us", 100, 1'000'000, "the executive's base tick, microseconds")};
    validate_table(*t, keys, {"tasks"}, file_, "[executive]", diags_, p);
    if (p.has("base_period_us")) board_.base_period_us = p.integer("base_period_us");

    const toml::table* tasks = subtable(*t, "tasks", file_, "[executive]", diags_);
    if (tasks == nullptr) {
      diags_.error(file_, pos(*t), "[executive] has no tasks table", "add [executive.tasks] naming each task's rate");
      return;
    }
    std::vector<std::string> known;
    for (const auto& info : task_catalog()) known.push_back(info.name);
    std::set<std::string> present;
    for (const auto& [key, node] : *tasks) {
      const std::string name(key.str());
      const auto info = std::find_if(task_catalog().begin(), task_catalog().end(),
                                     [&](const TaskInfo& i) { return i.name == name; });
      if (info == task_catalog().end()) {
        diags_.error(file_, position_of(key.source()), "unknown task '" + name + "' in [executive.tasks]",
                     did_you_mean(name, known));
        continue;
      }
      const toml::table* tt = node.as_table();
      const std::string where = "[executive.tasks." + name + "]";
      if (tt == nullptr) {
        diags_.error(file_, pos(node), where + " must be a table, found " + describe(node.type()),
                     "write " + name + " = { divisor = 1 }");
        continue;
      }
      ParamSet tp;
      validate_table(*tt, task_keys(), {}, file_, where, diags_, tp);
      present.insert(name);
      if (!tp.has("divisor") || !tp.has("offset") || !tp.has("budget_us") || !tp.has("overrun") ||
          !tp.has("thread") || !tp.has("inject_exec_us")) {
        continue;
      }
      TaskSpec spec{name,
                    static_cast<std::uint32_t>(tp.integer("divisor")),
                    static_cast<std::uint32_t>(tp.integer("offset")),
                    tp.integer("budget_us"),
                    tp.string("overrun"),
                    tp.string("thread"),
                    tp.integer("inject_exec_us"),
                    pos(node)};
      if (spec.offset >= spec.divisor) {
        diags_.error(file_, tp.position("offset"),
                     "'offset' in " + where + " must be less than its divisor " + std::to_string(spec.divisor) +
                         ", found " + std::to_string(spec.offset));
      }
      check_task_devices(*info, spec.position);
      if (spec.thread == "own" && !info->own_thread_ok) {
        diags_.error(file_, tp.position("thread"),
                     "task '" + name + "' cannot run in a thread of its own: it commands an actuator or shares a "
                     "device with another task",
                     "only tasks that read their own devices or channels may (localization, compass)");
      }
      board_.tasks.push_back(spec);
    }
    check_groups();
    check_hyperperiod();
    for (const auto& info : task_catalog()) {
      if (info.required && present.count(info.name) == 0) {
        diags_.error(file_, pos(*tasks), "[executive.tasks] is missing the task '" + info.name + "'", info.help);
      }
    }
    if (const auto* drive = board_.device("drive"); drive && runs_wheel_loops(*drive) && present.count("wheels") == 0) {
      diags_.error(file_, pos(*tasks),
                   "the drive runs its wheel-speed loops in software (backend '" + drive->backend +
                       "') but [executive.tasks] has no 'wheels' task to run them",
                   "add wheels = { divisor = 1 } (the fast rate group)");
    }
  }

  // Tasks with the same divisor and offset form a rate group: they share a thread, and
  // their budgets together must fit the period.
  void check_groups() {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<const TaskSpec*>> groups;
    for (const auto& t : board_.tasks) groups[{t.divisor, t.offset}].push_back(&t);
    for (const auto& [rate, members] : groups) {
      const std::int64_t period = board_.base_period_us * rate.first;
      std::int64_t budgets = 0;
      std::string names;
      for (const TaskSpec* t : members) {
        budgets += t->budget_us;
        names += (names.empty() ? "'" : ", '") + t->name + "'";
        if (t->thread != members.front()->thread) {
          diags_.error(file_, t->position,
                       "tasks '" + members.front()->name + "' and '" + t->name +
                           "' share a rate group (same divisor and offset) but not their thread ('" +
                           members.front()->thread + "' and '" + t->thread + "')",
                       "a rate group runs in one thread: give both the same thread");
        }
      }
      if (budgets > period) {
        diags_.error(file_, members.back()->position,
                     "the rate group of " + names + " (divisor " + std::to_string(rate.first) + ", offset " +
                         std::to_string(rate.second) + ") declares budgets of " + std::to_string(budgets) +
                         " us, more than its period of " + std::to_string(period) + " us");
      }
    }
  }

  // The executive wraps its phase counter at the least common multiple of the divisors
  // and refuses one beyond 2^32 ticks: say so here, with the file, not at run time.
  void check_hyperperiod() {
    std::uint64_t lcm = 1;
    for (const auto& t : board_.tasks) {
      lcm = lcm / std::gcd(lcm, std::uint64_t{t.divisor}) * t.divisor;
      if (lcm > (1ULL << 32)) {
        diags_.error(file_, t.position,
                     "the tasks' divisors have a least common multiple beyond 2^32 ticks (at task '" + t.name + "')",
                     "choose divisors that share factors, e.g. 1, 2, 4, 12, 24");
        return;
      }
    }
  }

  void check_task_devices(const TaskInfo& info, SourcePosition where) {
    for (const auto& role : info.needs_devices) {
      if (board_.devices.count(role) == 0) {
        diags_.error(file_, where, "task '" + info.name + "' needs the device '" + role + "', which the board lacks",
                     "add [devices." + role + "] or remove the task");
      }
    }
    if (!info.needs_any_device.empty() &&
        std::none_of(info.needs_any_device.begin(), info.needs_any_device.end(),
                     [&](const std::string& r) { return board_.devices.count(r) != 0; })) {
      std::string list;
      for (const auto& r : info.needs_any_device) list += (list.empty() ? "" : " or ") + r;
      diags_.error(file_, where, "task '" + info.name + "' needs a device: " + list, "add one or remove the task");
    }
  }

  void load_devices(const toml::table& root) {
    const toml::table* devices = subtable(root, "devices", file_, "the board file", diags_);
    if (devices == nullptr) {
      if (root.get("devices") == nullptr) diags_.error(file_, {1, 1}, "the board has no [devices] table");
      return;
    }
    for (const auto& [key, node] : *devices) {
      const std::string role(key.str());
      const RoleSpec* rs = registry_.role(role);
      if (rs == nullptr) {
        diags_.error(file_, position_of(key.source()), "unknown device role '" + role + "' in [devices]",
                     did_you_mean(role, registry_.role_names()));
        continue;
      }
      const std::string where = "[devices." + role + "]";
      const toml::table* t = node.as_table();
      if (t == nullptr) {
        diags_.error(file_, pos(node), where + " must be a table, found " + describe(node.type()));
        continue;
      }
      load_device(*rs, *t, where);
    }
    for (const auto& rs : registry_.roles()) {
      if (rs.required && board_.devices.count(rs.role) == 0) {
        diags_.error(file_, pos(*devices), "the board has no [devices." + rs.role + "], which every robot needs",
                     rs.help);
      }
    }
  }

  void load_device(const RoleSpec& rs, const toml::table& t, const std::string& where) {
    DeviceSpec spec;
    spec.role = rs.role;
    spec.kind = rs.kind;
    spec.position = position_of(t.source());
    const std::size_t errors_before = diags_.items().size();

    const toml::node* backend_node = t.get("backend");
    const BackendSpec* backend = nullptr;
    if (backend_node == nullptr) {
      diags_.error(file_, spec.position, where + " is missing 'backend' (a string)",
                   available_backends(rs.kind));
    } else if (auto name = backend_node->value_exact<std::string>()) {
      backend = registry_.backend(rs.kind, *name);
      if (backend == nullptr) {
        const auto names = registry_.backend_names(rs.kind);
        const std::string near = nearest_match(*name, names);
        diags_.error(file_, pos(*backend_node),
                     "unknown backend '" + *name + "' for " + where + " (a " + std::string(hal::to_string(rs.kind)) + ")",
                     near.empty() ? available_backends(rs.kind) : "did you mean '" + near + "'?");
      } else {
        spec.backend = *name;
        spec.board_backend = *name;
      }
    } else {
      diags_.error(file_, pos(*backend_node), "'backend' in " + where + " must be a string, found " +
                                                   describe(backend_node->type()));
    }

    // Keys: the role's, the backend's, `backend` itself and the optional `sim` table.
    std::vector<ParamSpec> specs = rs.params;
    if (backend != nullptr) specs.insert(specs.end(), backend->params.begin(), backend->params.end());
    std::vector<std::string> other = {"backend"};
    const BackendSpec* sim = registry_.backend(rs.kind, "sim");
    const bool sim_table_allowed = sim != nullptr && (backend == nullptr || backend->name != "sim");
    if (sim_table_allowed) other.push_back("sim");
    if (backend == nullptr) {
      // Without a known backend, its keys cannot be checked: check the role's only, and
      // do not call the others unknown.
      for (const auto& [key, node] : t) other.emplace_back(key.str());
    }
    ParamSet all;
    validate_table(t, specs, other, file_, where, diags_, all);
    for (const auto& [key, entry] : all.entries()) {
      const bool of_role = std::any_of(rs.params.begin(), rs.params.end(), [&k = key](const ParamSpec& s) { return s.key == k; });
      (of_role ? spec.role_params : spec.backend_params).set(key, entry);
    }
    const toml::table* st = sim_table_allowed ? subtable(t, "sim", file_, where, diags_) : nullptr;
    if (st != nullptr) {
      validate_table(*st, sim->params, {}, file_, where.substr(0, where.size() - 1) + ".sim]", diags_,
                     sim_params_[rs.role]);
      sim_params_present_.insert(rs.role);
    }
    if (diags_.items().size() != errors_before) devices_with_errors_.insert(rs.role);
    if (backend != nullptr && diags_.items().size() == errors_before) run_checks(rs, *backend, spec);
    if (backend != nullptr && diags_.items().size() == errors_before) {
      spec.virtual_time = backend->simulated || (backend->runs_in_virtual_time && backend->runs_in_virtual_time(spec));
    }
    board_.devices[rs.role] = std::move(spec);
  }

  void run_checks(const RoleSpec& rs, const BackendSpec& backend, const DeviceSpec& spec) {
    const std::string where = "[devices." + rs.role + "]";
    auto report = [&](const std::string& key, const std::string& message) {
      const auto p = spec.role_params.has(key) ? spec.role_params.position(key) : spec.backend_params.position(key);
      diags_.error(file_, p.line > 0 ? p : spec.position, "'" + key + "' in " + where + " " + message);
    };
    if (rs.check) rs.check(spec, report);
    if (backend.check) backend.check(spec, report);
  }

  std::string available_backends(hal::DeviceKind kind) const {
    const auto names = registry_.backend_names(kind);
    if (names.empty()) return "no backend for " + std::string(hal::to_string(kind)) + " devices is built in yet";
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "available: " : ", ") + n;
    return list;
  }

  void apply_simulate_options() {
    for (const auto& role : options_.simulate) {
      auto it = board_.devices.find(role);
      if (it == board_.devices.end()) {
        std::vector<std::string> roles;
        for (const auto& [r, d] : board_.devices) roles.push_back(r);
        diags_.error("--sim", {}, "the board has no device '" + role + "'", did_you_mean(role, roles));
        continue;
      }
      DeviceSpec& spec = it->second;
      const BackendSpec* sim = registry_.backend(spec.kind, "sim");
      if (sim == nullptr) {
        diags_.error("--sim", {}, "device '" + role + "' (a " + std::string(hal::to_string(spec.kind)) +
                                      ") has no sim backend");
        continue;
      }
      if (spec.backend == "sim") continue;
      spec.backend = "sim";
      spec.virtual_time = true;
      // The sim backend's keys come from [devices.<role>.sim], else from its defaults.
      ParamSet params;
      if (sim_params_present_.count(role) != 0) {
        params = sim_params_[role];
      } else {
        static const toml::table empty;
        validate_table(empty, sim->params, {}, file_, "[devices." + role + ".sim]", diags_, params);
      }
      spec.backend_params = params;
      const RoleSpec* rs = registry_.role(role);
      if (rs != nullptr && devices_with_errors_.count(role) == 0) run_checks(*rs, *sim, spec);
    }
  }

  bool any_simulated() const {
    return std::any_of(board_.devices.begin(), board_.devices.end(),
                       [](const auto& d) { return d.second.backend == "sim"; });
  }

  void load_world(const toml::table& root) {
    const toml::table* t = subtable(root, "world", file_, "the board file", diags_);
    static const toml::table empty;  // an absent [world] takes every default
    validate_table(t ? *t : empty, world_keys(), {}, file_, "[world]", diags_, board_.world);
  }

  void check_world_against_field() {
    const auto& f = board_.field;
    if (!(f.length_m > 0.0)) return;
    auto inside = [&](double x, double y) { return std::abs(x) <= f.length_m / 2 && std::abs(y) <= f.width_m / 2; };
    if (any_simulated()) {
      const double body = board_.world.number("body_radius_m");
      if (!(2.0 * body < std::min(f.length_m, f.width_m))) {
        diags_.error(file_, board_.world.position("body_radius_m"),
                     "'body_radius_m' in [world] is too large for the field '" + f.name + "' (" + format_size(f) + ")");
        return;
      }
      const auto& start = board_.world.numbers("start");
      if (!inside(start[0], start[1])) {
        diags_.error(file_, board_.world.position("start"),
                     "'start' in [world] is outside the field '" + f.name + "' (" + format_size(f) + ")");
      }
      const auto& ball = board_.world.numbers("ball");
      if (!inside(ball[0], ball[1])) {
        diags_.error(file_, board_.world.position("ball"),
                     "'ball' in [world] is outside the field '" + f.name + "' (" + format_size(f) + ")");
      }
      const auto& others = board_.world.points("other_robots");
      const double clearance = body + board_.world.number("other_robot_radius_m");
      for (std::size_t i = 0; i < others.size(); ++i) {
        const auto& o = others[i];
        if (!inside(o[0], o[1])) {
          diags_.error(file_, board_.world.position("other_robots"),
                       "'other_robots' in [world]: robot " + std::to_string(i + 1) + " is outside the field '" + f.name +
                           "' (" + format_size(f) + ")");
        } else if (std::hypot(o[0] - start[0], o[1] - start[1]) < clearance) {
          diags_.error(file_, board_.world.position("other_robots"),
                       "'other_robots' in [world]: robot " + std::to_string(i + 1) + " stands where the robot starts");
        }
      }
      // Where a foreign code is held; what its payload claims is the robot's to judge.
      const auto& code_at = board_.world.numbers("foreign_code_at");
      if (!board_.world.string("foreign_code").empty() && !inside(code_at[0], code_at[1])) {
        diags_.error(file_, board_.world.position("foreign_code_at"),
                     "'foreign_code_at' in [world] is outside the field '" + f.name + "' (" + format_size(f) + ")");
      }
    }
    if (board_.motion.has("path")) {
      const auto& path = board_.motion.points("path");
      if (path.size() < 2) {
        diags_.error(file_, board_.motion.position("path"), "'path' in [motion] needs at least two waypoints");
      }
      for (std::size_t i = 0; i < path.size(); ++i) {
        if (!inside(path[i][0], path[i][1])) {
          diags_.error(file_, board_.motion.position("path"),
                       "'path' point " + std::to_string(i) + " in [motion] is outside the field '" + f.name + "' (" +
                           format_size(f) + ")");
        }
      }
    }
  }

  // The route the motion task drives: [motion] path, or the file path_file names.
  void load_route() {
    const bool inline_path = board_.motion.has("path");
    const bool file = board_.motion.has("path_file");
    if (inline_path == file) {
      diags_.error(file_, inline_path ? board_.motion.position("path_file") : SourcePosition{},
                   inline_path ? "[motion] has both 'path' and 'path_file'" : "[motion] has no route",
                   inline_path ? "give one of them" : "add 'path = [[x, y], ...]' or 'path_file = \"paths/route.csv\"'");
      return;
    }
    auto& route = board_.route;
    if (file) {
      route = read_route_file(path_.parent_path() / board_.motion.string("path_file"), board_.field, diags_);
    } else {
      route.source = "[motion] path";
      for (const auto& p : board_.motion.points("path")) route.waypoints.push_back({p[0], p[1], std::nullopt, 0.0});
    }
    route.loop = board_.motion.boolean("loop");
  }

  static std::string format_size(const FieldSpec& f) {
    std::ostringstream out;
    out << f.length_m << " m x " << f.width_m << " m, centred on the origin";
    return out.str();
  }

  std::filesystem::path path_;
  std::string file_;
  const LoadOptions& options_;
  const Registry& registry_;
  Diagnostics diags_;
  Board board_;
  std::map<std::string, ParamSet> sim_params_;
  std::set<std::string> sim_params_present_;
  std::set<std::string> devices_with_errors_;  // their cross-key checks would read missing keys
};

}  // namespace

Board load_board(const std::filesystem::path& file, const LoadOptions& options) { return Loader(file, options).load(); }

field::Field load_field(const std::filesystem::path& file) {
  Diagnostics diags;
  field::Field f;
  if (!std::filesystem::is_regular_file(file)) {
    diags.error(file.string(), {}, "cannot read the file: no such file");
  } else {
    load_field_file(file, diags, f);
  }
  diags.throw_if_any();
  return f;
}

std::string describe_field(const field::Field& f) {
  std::ostringstream out;
  out << f.name << ": " << f.length_m << " m x " << f.width_m << " m";
  if (f.border_m > 0) out << " with a " << f.border_m << " m border (area " << f.area_length_m() << " m x " << f.area_width_m() << " m)";
  out << (f.walled ? ", walled" : "") << "\n";
  if (!f.source.empty()) out << "  source: " << f.source << "\n";
  out << "  " << f.lines.size() << " lines, " << f.circles.size() << " circles, " << f.goals.size() << " goals, "
      << f.poles.size() << " poles, " << f.beacons.size() << " beacons, " << f.coded_landmarks.size()
      << " coded landmarks, " << f.corners.size() << " corners, " << f.walls.size() << " walls\n";
  for (const auto& g : f.goals) out << "  goal " << g.name << " at [" << g.center[0] << ", " << g.center[1] << "]\n";
  for (const auto& p : f.poles) {
    out << "  pole " << p.id << " at [" << p.position[0] << ", " << p.position[1] << "]:";
    for (const auto& s : p.segment_names) out << " " << s;
    out << "\n";
  }
  for (const auto& b : f.beacons) {
    out << "  beacon " << b.id << " at [" << b.position[0] << ", " << b.position[1] << ", " << b.position[2] << "]\n";
  }
  for (const auto& c : f.coded_landmarks) {
    out << "  coded landmark " << c.id << " \"" << c.payload << "\" at [" << c.center[0] << ", " << c.center[1] << ", "
        << c.center[2] << "]\n";
  }
  for (const auto& c : f.corners) out << "  corner " << c.id << " (" << c.kind << ") at [" << c.position[0] << ", " << c.position[1] << "]\n";
  if (f.grid) out << "  grid: " << f.grid->columns << " x " << f.grid->rows << " blocks of " << f.grid->block_m << " m\n";
  return out.str();
}

bool Board::all_simulated() const {
  return std::all_of(devices.begin(), devices.end(), [](const auto& d) { return d.second.virtual_time; });
}

const DeviceSpec* Board::device(const std::string& role) const {
  auto it = devices.find(role);
  return it == devices.end() ? nullptr : &it->second;
}

const TaskSpec* Board::task(const std::string& task_name) const {
  for (const auto& t : tasks)
    if (t.name == task_name) return &t;
  return nullptr;
}

namespace {
void describe_params(std::ostringstream& out, const ParamSet& params) {
  for (const auto& [key, entry] : params.entries()) {
    out << key << " = " << to_toml(entry.value);
    if (entry.defaulted) out << "  # default";
    out << '\n';
  }
}
}  // namespace

std::string describe_board(const Board& board) {
  std::ostringstream out;
  out << "# " << board.file << ", resolved: every default filled in\n";
  out << "[board]\nname = " << to_toml(board.name) << "\ndescription = " << to_toml(board.description) << '\n';
  out << "field = " << to_toml(board.field.name) << "  # " << board.field.file << ": " << board.field.length_m
      << " m x " << board.field.width_m << " m\n\n";
  out << "[executive]\nbase_period_us = " << board.base_period_us << "\n\n[executive.tasks]\n";
  for (const auto& t : board.tasks) {
    const double hz = 1e6 / static_cast<double>(board.base_period_us * t.divisor);
    out << t.name << " = { divisor = " << t.divisor << ", offset = " << t.offset << ", budget_us = " << t.budget_us
        << ", overrun = " << to_toml(t.overrun) << ", thread = " << to_toml(t.thread);
    if (t.inject_exec_us > 0) out << ", inject_exec_us = " << t.inject_exec_us;
    out << " }  # " << hz << " Hz\n";
  }
  out << "\n[localization]\n";
  describe_params(out, board.localization);
  if (board.task("motion") != nullptr) {
    out << "\n[motion]\n";
    describe_params(out, board.motion);
  }
  if (board.task("strategy") != nullptr) {
    out << "\n[strategy]\n";
    describe_params(out, board.strategy);
  }
  if (board.task("head") != nullptr) {
    out << "\n[head]\n";
    describe_params(out, board.head);
  }
  if (board.task("camera") != nullptr) {
    out << "\n[vision]\n";
    describe_params(out, board.vision);
  }
  out << "\n[world]\n";
  describe_params(out, board.world);
  out << "\n[run]\n";
  describe_params(out, board.run);
  for (const auto& [role, d] : board.devices) {
    out << "\n[devices." << role << "]  # " << hal::to_string(d.kind);
    if (d.backend != d.board_backend) out << ", switched from '" << d.board_backend << "' by --sim";
    out << "\nbackend = " << to_toml(d.backend) << '\n';
    describe_params(out, d.role_params);
    describe_params(out, d.backend_params);
  }
  return out.str();
}

}  // namespace touchline::boards
