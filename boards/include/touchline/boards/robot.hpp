#pragma once
// A running robot: the devices of a board, built by the registry's factories, and the
// tasks of its schedule on the executive, in virtual or real time. run_robot() plays one
// match and returns what happened, measured against the simulated world's truth.

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "touchline/boards/board.hpp"

namespace touchline::boards {

// A task the schedule of a board may name, and the devices it needs.
struct TaskInfo {
  std::string name;
  std::vector<std::string> needs_devices;      // every one of these
  std::vector<std::string> needs_any_device;   // at least one of these, if not empty
  bool required = false;
  std::string help;
};
const std::vector<TaskInfo>& task_catalog();

// The robot could not run: a device failed to configure or start.
class RunError : public std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct RunOptions {
  double duration_s = 60.0;
  std::uint64_t seed = 1;
  bool realtime = false;  // pace on the real clock even when everything is simulated
  // Called now and then with the fraction done (0..1); for a progress bar.
  std::function<void(double)> progress;
};

struct TaskReport {
  std::string name;
  std::uint32_t divisor = 0;
  std::uint32_t offset = 0;
  std::int64_t period_us = 0;
  std::uint64_t releases = 0;
  std::uint64_t overruns = 0;
  double exec_us_mean = 0.0;
  double exec_us_max = 0.0;
};

struct DeviceReport {
  std::string role;
  std::string backend;
  std::string kind;
  std::string health;  // ok / degraded / failed
  std::uint64_t operations = 0;
  std::uint64_t errors = 0;
  std::uint64_t timeouts = 0;
  std::string last_error;
};

struct LocalizationReport {
  std::string method;
  std::uint64_t samples = 0;  // estimates compared with the truth
  double position_rmse_m = 0.0;
  double position_error_max_m = 0.0;
  double heading_rmse_deg = 0.0;
  double final_sigma_x_m = 0.0;  // the estimate's own uncertainty at the end
  double final_sigma_y_m = 0.0;
};

struct RunSummary {
  std::string touchline_version;
  std::string board;
  std::uint64_t seed = 0;
  std::string time_mode;  // "virtual" or "real"
  double duration_s = 0.0;
  double wall_time_s = 0.0;

  std::int64_t base_period_us = 0;
  std::uint64_t ticks = 0;
  std::uint64_t overruns = 0;
  std::uint64_t slips = 0;
  std::uint64_t hyperperiod_ticks = 0;
  double utilization = 0.0;  // measured: share of time spent in tasks
  std::vector<TaskReport> tasks;  // in execution order

  LocalizationReport localization;
  std::vector<DeviceReport> devices;  // by role
  double distance_driven_m = 0.0;     // ground truth
  std::uint64_t laps = 0;
  std::uint64_t wall_contacts = 0;
  double ball_held_s = 0.0;

  std::string trace_hash;
};

// Plays one match. Throws RunError when a device cannot be configured or started.
RunSummary run_robot(const Board& board, const RunOptions& options);

// The summary as the JSON object of `touchline run --summary`.
std::string summary_json(const RunSummary& summary);
// The summary as a few lines for people.
std::string summary_text(const RunSummary& summary);

}  // namespace touchline::boards
