#include "pid_command.hpp"

#include "exit_status.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <thread>

#include "step_plot.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/drive_geometry.hpp"
#include "touchline/boards/registry.hpp"
#include "touchline/boards/world_config.hpp"
#include "touchline/control/pid_wheel_drive.hpp"
#include "touchline/control/step_test.hpp"
#include "touchline/drivers/monotonic_clock.hpp"
#include "touchline/executive/virtual_clock.hpp"

namespace touchline::apps {

namespace {

// The goals of issue #7 for a tuned loop; printed next to the measurement.
constexpr double kOvershootGoal = 0.10;
constexpr double kSteadyErrorGoal = 0.02;


}  // namespace

void add_pid_commands(CLI::App& app, PidArgs& a, PidCommands& c) {
  auto* pid = app.add_subcommand("pid", "Tune the drive's wheel-speed loops");
  pid->require_subcommand(1);
  c.step = pid->add_subcommand("step", "Step one wheel's speed and measure the response (rise, overshoot, error)");
  c.step->add_option("--board", a.board_file, "Board file (TOML) whose drive runs its loops in software")
      ->required()
      ->check(CLI::ExistingFile);
  c.step->add_option("--wheel", a.wheel, "The wheel: left or right (differential), wheel0.. (omni), or its index")
      ->capture_default_str();
  c.step->add_option("--speed", a.speed_m_s, "The step's set point, metres per second at the wheel's rim")
      ->capture_default_str();
  c.step->add_option("--duration", a.duration_s, "Seconds recorded after the step")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 60.0));
  c.step->add_option("--before", a.before_s, "Seconds recorded at rest before the step")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10.0));
  c.step->add_option("--plot", a.plot, "The SVG plot to write (default: pid-step-<wheel>.svg)");
  c.step->add_option("--csv", a.csv, "Also write the response as CSV: t_s,target_rad_s,speed_rad_s,duty");
  c.step->add_option("--sim", a.sim, "Switch a device to its sim backend (repeatable)");
  c.step->add_option("--seed", a.seed, "Seed of the simulated world")->capture_default_str();
  c.step->add_flag("--yes", a.yes, "On real hardware, start at once instead of after a 3 s warning");
}

bool pid_command_chosen(const PidCommands& c) { return c.step && *c.step; }

int run_pid_command(const PidArgs& a, const PidCommands&) {
  const auto board = boards::load_board(a.board_file, {a.sim});
  const auto* spec = board.device("drive");
  if (!boards::runs_wheel_loops(*spec)) {
    return fail(a.board_file + ": the drive (backend '" + spec->backend +
                    "') runs no software speed loop to tune; use backend \"pid\", or \"sim\" with loop = \"pid\"",
                kUsage);
  }
  const hal::WheelGeometry geometry = boards::drive_geometry(spec->role_params);
  std::size_t wheel = geometry.wheel_count;
  std::string names;
  for (std::size_t i = 0; i < geometry.wheel_count; ++i) {
    const std::string n = geometry.base == hal::DriveBase::differential ? (i == 0 ? "left" : "right")
                                                                           : "wheel" + std::to_string(i);
    if (a.wheel == n || a.wheel == std::to_string(i)) wheel = i;
    names += (names.empty() ? "" : ", ") + n;
  }
  if (wheel == geometry.wheel_count) return fail("no wheel '" + a.wheel + "' on this drive; wheels are: " + names, kUsage);
  const double setpoint = a.speed_m_s / geometry.wheel_radius_m;
  if (!(std::abs(setpoint) <= geometry.max_wheel_speed_rad_s)) {
    return fail("--speed " + std::to_string(a.speed_m_s) + " m/s is " + std::to_string(setpoint) +
                    " rad/s, beyond the drive's max_wheel_speed_rad_s of " +
                    std::to_string(geometry.max_wheel_speed_rad_s),
                kUsage);
  }
  const auto task = std::find_if(board.tasks.begin(), board.tasks.end(), [](const auto& t) { return t.name == "wheels"; });
  const auto period = std::chrono::microseconds(board.base_period_us * task->divisor);

  // The simulated drive runs in virtual time against the board's world; a real one on the
  // monotonic clock, its wheel really turning.
  std::unique_ptr<hal::Clock> clock;
  if (spec->virtual_time) {
    clock = std::make_unique<executive::VirtualClock>();
  } else {
    clock = std::make_unique<drivers::MonotonicClock>();
  }
  std::unique_ptr<mocks::SimWorld> world;
  if (spec->backend == "sim") {
    world = std::make_unique<mocks::SimWorld>(boards::world_config(board, a.seed, clock->now()));
  }
  const auto* backend = board.registry->backend(spec->kind, spec->backend);
  boards::BuildContext ctx{*clock, world.get(), &board.field.model, &board};
  auto device = backend->make(*spec, ctx);
  auto* drive = dynamic_cast<control::PidWheelDrive*>(device.get());
  if (drive == nullptr) return fail("the drive's backend '" + spec->backend + "' is not a software loop", kUsage);
  if (auto r = drive->configure(); !r) return fail(std::string(r.error().message()), kFailure);
  if (!spec->virtual_time && !a.yes) {
    std::cerr << "touchline: the " << drive->wheel_name(wheel) << " wheel will turn at " << a.speed_m_s
              << " m/s for " << a.duration_s << " s: lift the robot off the ground (starting in 3 s; --yes skips this)\n";
    std::this_thread::sleep_for(std::chrono::seconds(3));
  }
  if (auto r = drive->start(); !r) return fail(std::string(r.error().message()), kFailure);

  control::StepTestConfig c;
  c.wheel = wheel;
  c.setpoint_rad_s = setpoint;
  c.before_s = a.before_s;
  c.duration_s = a.duration_s;
  c.period = period;
  const auto trace = control::run_step_test(*drive, *clock, c);
  (void)drive->stop();
  if (!trace) return fail(std::string(trace.error().message()), kFailure);

  const auto& m = trace->metrics;
  const std::string where = spec->virtual_time ? "simulated, virtual time" : "real hardware";
  std::printf("%s: wheel %s, step to %.3f m/s (%.3f rad/s), %s, loop at %.0f Hz\n", a.board_file.c_str(),
              drive->wheel_name(wheel).c_str(), a.speed_m_s, setpoint, where.c_str(),
              1.0 / hal::to_seconds(period));
  if (m.rise_time_s >= 0.0) {
    std::printf("  rise time (10-90 %%)  %.3f s\n", m.rise_time_s);
  } else {
    std::printf("  rise time (10-90 %%)  never reached 90 %% of the set point\n");
  }
  std::printf("  overshoot            %.1f %%  (goal < %.0f %%: %s)\n", 100.0 * m.overshoot_fraction,
              100.0 * kOvershootGoal, m.overshoot_fraction < kOvershootGoal ? "met" : "missed");
  std::printf("  steady-state error   %.2f %%  (goal < %.0f %%: %s)\n", 100.0 * m.steady_state_error_fraction,
              100.0 * kSteadyErrorGoal, m.steady_state_error_fraction < kSteadyErrorGoal ? "met" : "missed");
  if (m.settling_time_s >= 0.0) std::printf("  settling time (2 %%)  %.3f s\n", m.settling_time_s);
  std::printf("  peak duty            %.2f%s\n", trace->peak_duty,
              trace->peak_duty >= 0.999 ? " (saturated: the set point asks for most of what the motor has)" : "");

  const std::string plot = a.plot.empty() ? "pid-step-" + drive->wheel_name(wheel) + ".svg" : a.plot;
  std::ofstream svg(plot);
  char title[160];
  std::snprintf(title, sizeof title, "%s: wheel %s, step to %.3g m/s (%.3g rad/s), %s", board.name.c_str(),
                drive->wheel_name(wheel).c_str(), a.speed_m_s, setpoint, where.c_str());
  svg << step_plot_svg(*trace, title);
  if (!svg) return fail("cannot write the plot to " + plot, kFailure);
  std::printf("  plot                 %s\n", plot.c_str());
  if (!a.csv.empty()) {
    std::ofstream out(a.csv);
    out << "t_s,target_rad_s,speed_rad_s,duty\n";
    for (std::size_t i = 0; i < trace->t_s.size(); ++i) {
      out << trace->t_s[i] << ',' << trace->target_rad_s[i] << ',' << trace->speed_rad_s[i] << ',' << trace->duty[i]
          << '\n';
    }
    if (!out) return fail("cannot write " + a.csv, kFailure);
    std::printf("  csv                  %s\n", a.csv.c_str());
  }
  return kOk;
}

}  // namespace touchline::apps
