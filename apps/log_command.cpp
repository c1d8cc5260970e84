// `touchline replay` and `touchline log info`.

#include "log_command.hpp"

#include <iostream>

#include "exit_status.hpp"
#include "summary_output.hpp"
#include "touchline/boards/robot.hpp"
#include "touchline/recording/log_file.hpp"

namespace touchline::apps {

void add_log_commands(CLI::App& app, LogArgs& args, LogCommands& commands) {
  commands.replay = app.add_subcommand(
      "replay", "Run the robot's software again on a log's recorded inputs, with no device, and check its trace hash");
  commands.replay->add_option("file", args.file, "The log (touchline run --record FILE)")->required();
  commands.replay->add_option("--summary", args.summary_file, "Write the JSON summary to this file");
  commands.replay->add_flag("--quiet,-q", args.quiet, "Print nothing but errors (and a divergence)");

  auto* log = app.add_subcommand("log", "Look into a log of touchline run --record");
  log->require_subcommand(1);
  commands.info = log->add_subcommand("info", "What a log holds: the run, and per device its records, bytes and span");
  commands.info->add_option("file", args.file, "The log")->required();
}

bool log_command_chosen(const LogCommands& commands) {
  return (commands.replay != nullptr && *commands.replay) || (commands.info != nullptr && *commands.info);
}

int run_log_command(const LogArgs& args, const LogCommands& commands) {
  try {
    if (*commands.info) {
      const recording::LogFile log(args.file);
      std::cout << recording::describe_log(log);
      return kOk;
    }
    const auto summary = boards::replay_robot(args.file);
    if (const int status = report_summary(summary, args.summary_file, args.quiet); status != kOk) return status;
    const auto& r = summary.replay;
    if (!r.divergence.empty()) {
      std::cerr << "touchline: replay diverged: " << r.divergence << '\n';
      return kFailure;
    }
    if (r.log_complete && !r.trace_hash_matches) {
      return fail("replay: trace hash " + summary.trace_hash + ", the recorded run's was " + r.recorded_trace_hash,
                  kFailure);
    }
    return kOk;
  } catch (const recording::LogError& e) {
    return fail(e.what(), kUsage);
  }
}

}  // namespace touchline::apps
