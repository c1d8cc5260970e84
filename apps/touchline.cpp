// touchline: run a robot from its board file, or check a board file.
//
// Exit status: 0 success; 2 usage or configuration error (message on stderr);
// 1 failure at run time.

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "calibrate_command.hpp"
#include "localize_command.hpp"
#include "camera_command.hpp"
#include "devices_command.hpp"
#include "dxl_command.hpp"
#include "exit_status.hpp"
#include "log_command.hpp"
#include "summary_output.hpp"
#include "pid_command.hpp"
#include "stop_signals.hpp"
#include "vision_command.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/registry.hpp"
#include "touchline/boards/robot.hpp"
#include "touchline/boards/route_file.hpp"
#include "touchline/drivers/monotonic_clock.hpp"
#include "touchline/executive/executive.hpp"
#include "touchline/image/png.hpp"
#include "touchline/plot/run_plot.hpp"
#include "touchline/version.hpp"

namespace {

using touchline::apps::kOk;
using touchline::apps::kFailure;
using touchline::apps::kUsage;

using touchline::boards::BoardError;

void print_board_error(const BoardError& e, const char* where = "the board") {
  for (const auto& d : e.diagnostics()) std::cerr << d.format() << '\n';
  const auto n = e.diagnostics().size();
  std::cerr << n << (n == 1 ? " error" : " errors") << " in " << where << '\n';
}

// A fault in the --path file, told apart from the board's.
struct RouteFileError {
  BoardError error;
};

// A one-line progress bar on stderr, drawn only when stderr is a terminal.
class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled) {}
  void update(double fraction) {
    if (!enabled_) return;
    const int width = 40;
    const int filled = static_cast<int>(fraction * width);
    std::fprintf(stderr, "\r[%.*s%*s] %3d%%", filled, "########################################", width - filled, "",
                 static_cast<int>(fraction * 100.0));
    if (fraction >= 1.0) std::fprintf(stderr, "\r%*s\r", width + 8, "");
    std::fflush(stderr);
  }

 private:
  bool enabled_;
};

struct RunArgs {
  std::string board_file;
  std::vector<std::string> sim;
  double duration = 0.0;
  bool duration_set = false;
  std::uint64_t seed = 1;
  std::string summary_file;
  std::string plot_file;
  std::string path_file;  // --path: a route file instead of the board's route
  bool realtime = false;
  bool quiet = false;
  touchline::executive::RealtimeSetup rt;
  std::string record_file;
};

int run_command(const RunArgs& a) {
  const auto& [board_file, sim, duration, duration_set, seed, summary_file, plot_file, path_file, realtime, quiet, rt, record] = a;
  const auto board = touchline::boards::load_board(board_file, {sim});
  touchline::boards::RunOptions options;
  if (!path_file.empty()) {
    try {
      options.route = touchline::boards::load_route_file(path_file, board.field);
    } catch (const BoardError& e) {
      throw RouteFileError{e};
    }
    options.route->loop = board.route.loop;  // the board's [motion] loop decides
  }
  options.duration_s = duration_set ? duration : board.run.number("duration_s");
  options.seed = seed;
  options.realtime = realtime;
  options.realtime_setup = rt;
  ProgressBar bar(!quiet && isatty(STDERR_FILENO) != 0);
  options.progress = [&bar](double f) { bar.update(f); };
  if (!plot_file.empty()) {
    // Found out now, not after a long run: the file can be written (appending leaves an
    // existing one as it is until the plot replaces it).
    if (!std::ofstream(plot_file, std::ios::app)) {
      std::cerr << "touchline: cannot write the plot to " << plot_file << '\n';
      return kFailure;
    }
    options.keep_track = true;
  }

  options.record_file = record;
  // From here on SIGTERM and SIGINT stop the robot safely and end the run with its summary.
  options.stop_request = &touchline::apps::install_stop_signals();

  const auto summary = touchline::boards::run_robot(board, options);
  if (const int status = touchline::apps::report_summary(summary, summary_file, quiet); status != kOk) return status;
  if (!plot_file.empty()) {
    if (const auto err = touchline::plot::write_run_plot(plot_file, summary, board); !err.empty()) {
      std::cerr << "touchline: cannot write the plot: " << err << '\n';
      return kFailure;
    }
    if (!quiet) std::cout << "plot written to " << plot_file << '\n';
  }
  for (const auto& w : summary.realtime_warnings) std::cerr << "touchline: warning: " << w << '\n';
  if (summary.stopped_on_request) {
    // A stop asked for is a success (systemd's `stop` sends SIGTERM): exit 0.
    std::fprintf(stderr, "touchline: stopped by %s after %.3f s: wheels to zero, head held, %.1f ms after the signal\n",
                 touchline::boards::signal_name(summary.stop_signal).c_str(), summary.duration_s, summary.stop_latency_ms);
  }
  if (summary.stopped_by_overrun) {
    std::cerr << "touchline: stopped: task '" << summary.stopped_task << "' overran its deadline (policy stop)\n";
    return kFailure;
  }
  return kOk;
}

// An empty task at `rate_hz` on the real clock: how late does the tick thread wake?
int latency_command(double rate_hz, double seconds, const touchline::executive::RealtimeSetup& rt, bool json) {
  touchline::drivers::MonotonicClock clock;
  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(1e9 / rate_hz)));
  touchline::executive::Executive exec({period, rt}, clock);
  exec.add_task({"empty", 1, 0}, [](const touchline::executive::TickContext&) {});
  exec.load();
  const auto ticks = static_cast<std::uint64_t>(std::llround(seconds * rate_hz));
  exec.run_ticks(ticks);
  exec.shutdown();
  const auto& h = exec.wakeup_latency();
  for (const auto& w : exec.realtime_warnings()) std::cerr << "touchline: warning: " << w << '\n';
  if (json) {
    std::printf("{\"rate_hz\": %.3f, \"seconds\": %.3f, \"rt_priority\": %d, \"samples\": %llu, \"slips\": %llu, "
                "\"wakeup_latency_us\": {\"p50\": %.1f, \"p99\": %.1f, \"max\": %.1f, \"mean\": %.2f}}\n",
                rate_hz, seconds, rt.priority, static_cast<unsigned long long>(h.count()),
                static_cast<unsigned long long>(exec.slips()), h.percentile_us(0.5), h.percentile_us(0.99), h.max_us(),
                h.mean_us());
  } else {
    std::printf("wake-up latency over %llu ticks at %.1f Hz%s: p50 %.1f us, p99 %.1f us, max %.1f us (%llu slips)\n",
                static_cast<unsigned long long>(h.count()), rate_hz,
                rt.priority > 0 ? (" at SCHED_FIFO " + std::to_string(rt.priority)).c_str() : "",
                h.percentile_us(0.5), h.percentile_us(0.99), h.max_us(), static_cast<unsigned long long>(exec.slips()));
  }
  return kOk;
}

int check_board_command(const std::string& board_file, const std::vector<std::string>& sim) {
  const auto board = touchline::boards::load_board(board_file, {sim});
  std::cout << touchline::boards::describe_board(board);
  std::cout << "# " << board_file << ": ok\n";
  return kOk;
}

int check_field_command(const std::string& file) {
  const auto f = touchline::boards::load_field(file);
  std::cout << touchline::boards::describe_field(f) << "# " << file << ": ok\n";
  return kOk;
}

int render_command(const std::string& board_file, const std::string& at, double pan_deg, double tilt_deg,
                   const std::string& camera, const std::string& out) {
  double x = 0, y = 0, theta = 0;
  char tail = 0;
  if (std::sscanf(at.c_str(), "%lf,%lf,%lf%c", &x, &y, &theta, &tail) != 3) {
    std::cerr << "touchline: --at must be x,y,theta_deg (metres and degrees), found '" << at << "'\n";
    return kUsage;
  }
  const auto board = touchline::boards::load_board(board_file, {{camera}});
  touchline::boards::Robot robot(board, {});
  std::vector<std::uint8_t> rgb;
  const auto size = robot.render_view(camera, {x, y, touchline::hal::deg_to_rad(theta)},
                                      touchline::hal::deg_to_rad(pan_deg), touchline::hal::deg_to_rad(tilt_deg), rgb);
  if (const auto err = touchline::image::write_png_rgb(out, rgb, size[0], size[1]); !err.empty()) {
    std::cerr << "touchline: " << err << '\n';
    return kFailure;
  }
  std::cout << "wrote " << out << ": " << size[0] << " x " << size[1] << ", what " << camera << " sees from (" << x
            << ", " << y << ") facing " << theta << " deg, head at pan " << pan_deg << ", tilt " << tilt_deg << " deg\n";
  return kOk;
}

int backends_command() {
  const auto& registry = touchline::boards::Registry::builtin();
  auto print_params = [](const std::vector<touchline::boards::ParamSpec>& params) {
    for (const auto& p : params) {
      std::cout << "      " << p.key << " (" << to_string(p.type).substr(to_string(p.type).find(' ') + 1);
      if (p.required) {
        std::cout << ", required";
      } else if (p.default_value) {
        std::cout << ", default " << touchline::boards::to_toml(*p.default_value);
      }
      std::cout << "): " << p.help << '\n';
    }
  };
  for (const auto& role : registry.roles()) {
    std::cout << "[devices." << role.role << "]  " << touchline::hal::to_string(role.kind)
              << (role.required ? ", required" : "") << ": " << role.help << '\n';
    print_params(role.params);
    const auto names = registry.backend_names(role.kind);
    if (names.empty()) std::cout << "    no backend built in yet\n";
    for (const auto& name : names) {
      const auto* b = registry.backend(role.kind, name);
      std::cout << "    backend = \"" << name << "\": " << b->help << '\n';
      print_params(b->params);
    }
  }
  return kOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"touchline: hardware abstraction, drivers and a deterministic executive for small soccer robots.\n"
               "Runs a robot described by a board file, in virtual time when every device is simulated."};
  app.set_version_flag("--version", std::string("touchline ") + touchline::kVersion);
  app.require_subcommand(1);

  RunArgs ra;
  auto* run = app.add_subcommand("run", "Run a robot for one match and print what happened");
  run->add_option("--board", ra.board_file, "Board file (TOML)")->required()->check(CLI::ExistingFile);
  auto* duration_opt = run->add_option("--duration", ra.duration, "Match length in seconds (default: the board's [run] duration_s)")
                           ->check(CLI::PositiveNumber);
  run->add_option("--seed", ra.seed, "Seed of every simulated noise source")->capture_default_str();
  run->add_option("--summary", ra.summary_file, "Write the JSON summary to this file");
  run->add_option("--plot", ra.plot_file,
                  "Draw the run into this PNG: the field, the true path, each method's estimate, 95% ellipses, "
                  "the landmarks seen (docs/plots.md)");
  run->add_option("--path", ra.path_file,
                  "Drive the route in this CSV file (x, y[, heading_deg[, stop_s]] a line) instead of the board's; "
                  "looped or once as the board's [motion] loop says");
  run->add_flag("--realtime", ra.realtime, "Pace the schedule on the real clock (virtual time is the default when every device is simulated)");
  run->add_option("--sim", ra.sim, "Switch a device to its sim backend (repeatable): --sim pan_tilt");
  run->add_flag("--quiet,-q", ra.quiet, "Print nothing but errors");
  run->add_option("--record", ra.record_file,
                  "Record every device input (frames included) and output command into this log (docs/log-format.md)");
  auto add_rt_options = [](CLI::App* cmd, touchline::executive::RealtimeSetup& rt) {
    cmd->add_option("--rt-priority", rt.priority, "SCHED_FIFO priority of the tick thread (slower groups run below it)")
        ->check(CLI::Range(1, 99));
    cmd->add_flag("--lock-memory", rt.lock_memory, "Lock the process's memory (mlockall)");
    cmd->add_option("--cpu", rt.cpu, "Pin the executive's threads to this CPU")->check(CLI::NonNegativeNumber);
    cmd->add_flag("--no-deep-idle", rt.no_deep_idle,
                  "Hold /dev/cpu_dma_latency at 0 while running (keeps CPUs out of deep idle, as cyclictest does)");
  };
  add_rt_options(run, ra.rt);

  double latency_rate = 1000.0;
  double latency_seconds = 5.0;
  bool latency_json = false;
  touchline::executive::RealtimeSetup latency_rt;
  auto* latency = app.add_subcommand("latency", "Measure how late the tick thread wakes on this machine, as cyclictest does");
  latency->add_option("--rate", latency_rate, "Tick rate in Hz")->capture_default_str()->check(CLI::Range(1.0, 100000.0));
  latency->add_option("--seconds", latency_seconds, "How long to measure")->capture_default_str()->check(CLI::PositiveNumber);
  latency->add_flag("--json", latency_json, "Print one JSON object");
  add_rt_options(latency, latency_rt);

  std::string check_file;
  std::vector<std::string> check_sim;
  auto* check = app.add_subcommand("check-board", "Validate a board file and print it resolved, with every default");
  check->add_option("file", check_file, "Board file (TOML)")->required()->check(CLI::ExistingFile);
  check->add_option("--sim", check_sim, "Switch a device to its sim backend (repeatable)");

  std::string field_file;
  auto* check_field = app.add_subcommand("check-field", "Validate a field file and print what it holds");
  check_field->add_option("file", field_file, "Field file (TOML), e.g. boards/fields/ballblaster.toml")
      ->required()
      ->check(CLI::ExistingFile);

  std::string render_board, render_at, render_camera = "head_camera", render_out = "frame.png";
  double render_pan = 0.0, render_tilt = 0.0;
  auto* render = app.add_subcommand("render", "Write a PNG of what a board's simulated camera sees from a pose");
  render->add_option("--board", render_board, "Board file (TOML)")->required()->check(CLI::ExistingFile);
  render->add_option("--at", render_at, "The robot's pose: x,y,theta_deg (metres, degrees), e.g. -0.5,0,30")->required();
  render->add_option("--pan", render_pan, "Head pan, degrees (left positive)")->capture_default_str();
  render->add_option("--tilt", render_tilt, "Head tilt, degrees (up positive)")->capture_default_str();
  render->add_option("--camera", render_camera, "The camera's role")->capture_default_str();
  render->add_option("--out", render_out, "The PNG file to write")->capture_default_str();

  auto* backends = app.add_subcommand("backends", "List the device roles a board may name, their backends and parameters");

  touchline::apps::DxlArgs dxl_args;
  touchline::apps::DxlCommands dxl_commands;
  touchline::apps::add_dxl_commands(app, dxl_args, dxl_commands);

  touchline::apps::CameraArgs camera_args;
  touchline::apps::CameraCommands camera_commands;
  touchline::apps::add_camera_commands(app, camera_args, camera_commands);

  touchline::apps::PidArgs pid_args;
  touchline::apps::PidCommands pid_commands;
  touchline::apps::add_pid_commands(app, pid_args, pid_commands);

  touchline::apps::CalibrateArgs calibrate_args;
  touchline::apps::CalibrateCommands calibrate_commands;
  touchline::apps::add_calibrate_commands(app, calibrate_args, calibrate_commands);
  touchline::apps::LocalizeArgs localize_args;
  touchline::apps::LocalizeCommands localize_commands;
  touchline::apps::add_localize_commands(app, localize_args, localize_commands);
  touchline::apps::VisionArgs vision_args;
  touchline::apps::VisionCommands vision_commands;
  touchline::apps::add_vision_commands(app, vision_args, vision_commands);
  touchline::apps::LogArgs log_args;
  touchline::apps::LogCommands log_commands;
  touchline::apps::add_log_commands(app, log_args, log_commands);
  touchline::apps::DevicesArgs devices_args;
  auto* devices = touchline::apps::add_devices_command(app, devices_args);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help, version or the error
    return code == 0 ? kOk : kUsage;
  }

  try {
    if (*run) {
      ra.duration_set = duration_opt->count() > 0;
      return run_command(ra);
    }
    if (*latency) return latency_command(latency_rate, latency_seconds, latency_rt, latency_json);
    if (*check) return check_board_command(check_file, check_sim);
    if (*check_field) return check_field_command(field_file);
    if (*render) return render_command(render_board, render_at, render_pan, render_tilt, render_camera, render_out);
    if (*backends) return backends_command();
    if (touchline::apps::dxl_command_chosen(dxl_commands)) return touchline::apps::run_dxl_command(dxl_args, dxl_commands);
    if (touchline::apps::pid_command_chosen(pid_commands)) return touchline::apps::run_pid_command(pid_args, pid_commands);
    if (touchline::apps::calibrate_command_chosen(calibrate_commands))
      return touchline::apps::run_calibrate_command(calibrate_args, calibrate_commands);
    if (touchline::apps::localize_command_chosen(localize_commands))
      return touchline::apps::run_localize_command(localize_args, localize_commands);
    if (*devices) return touchline::apps::run_devices_command(devices_args);
    if (touchline::apps::log_command_chosen(log_commands)) return touchline::apps::run_log_command(log_args, log_commands);
    if (touchline::apps::vision_command_chosen(vision_commands)) {
      return touchline::apps::run_vision_command(vision_args, vision_commands);
    }
    if (touchline::apps::camera_command_chosen(camera_commands)) {
      return touchline::apps::run_camera_command(camera_args, camera_commands);
    }
  } catch (const RouteFileError& e) {
    print_board_error(e.error, "the route file");
    return kUsage;
  } catch (const BoardError& e) {
    print_board_error(e);
    return kUsage;
  } catch (const touchline::boards::RunError& e) {
    std::cerr << "touchline: " << e.what() << '\n';
    return kFailure;
  } catch (const std::exception& e) {
    std::cerr << "touchline: internal error: " << e.what() << '\n';
    return kFailure;
  }
  return kUsage;
}
