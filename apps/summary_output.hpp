#pragma once
// A run's summary to the terminal and to --summary FILE, the same for `run` and `replay`.

#include <fstream>
#include <iostream>
#include <string>

#include "exit_status.hpp"
#include "touchline/boards/robot.hpp"

namespace touchline::apps {

// Prints the summary (unless quiet) and writes its JSON to `file` (when given); kFailure
// when the file cannot be written.
inline int report_summary(const touchline::boards::RunSummary& summary, const std::string& file, bool quiet) {
  if (!quiet) std::cout << touchline::boards::summary_text(summary);
  if (file.empty()) return kOk;
  std::ofstream out(file);
  out << touchline::boards::summary_json(summary);
  out.close();
  if (!out) return fail("cannot write the summary to " + file, kFailure);
  if (!quiet) std::cout << "summary written to " << file << '\n';
  return kOk;
}

}  // namespace touchline::apps
