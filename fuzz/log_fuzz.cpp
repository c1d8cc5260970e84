// libFuzzer target for recorded logs (recording/log_file.hpp): the file `touchline log
// info` and `touchline replay` open, which may come from another machine, a killed run, a
// full disk or an older touchline.
//
// Input: the bytes of a log file (an SQLite database when it is one).
//
// Checked on every input: opening either gives a log or throws LogError, nothing else; a
// log that opens is described, and each of its devices' records is read through a cursor
// (LogError the only failure), each record's arguments described when its call is known;
// a device's records come in sequence order.
// Any disagreement is __builtin_trap(), so libFuzzer reports it as a crash.

#include <cstddef>
#include <cstdint>
#include <exception>
#include <limits>

#include "fuzz_files.hpp"
#include "touchline/recording/log_file.hpp"
#include "touchline/recording/log_schema.hpp"

namespace recording = touchline::recording;
using touchline::fuzz::check;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const touchline::fuzz::FuzzFiles files;
  const auto path = files.write("run.tlog", data, size);
  // A log's -wal or -journal from the last input must not be taken for this one's.
  files.write("run.tlog-wal", data, 0);
  files.write("run.tlog-journal", data, 0);
  try {
    const recording::LogFile log(path.string());
    check(!recording::describe_log(log).empty());
    for (const auto& device : log.devices()) {
      try {
        recording::RecordCursor cursor(path.string(), device.id);
        recording::LogRecord record;
        std::int64_t last_seq = std::numeric_limits<std::int64_t>::min();
        for (int n = 0; n < 10'000 && cursor.next(record); ++n) {
          check(record.seq > last_seq);
          last_seq = record.seq;
          if (record.call) (void)recording::describe_args(*record.call, record.args);
        }
      } catch (const recording::LogError&) {
        // a damaged device table or record: said, not crashed
      }
    }
  } catch (const recording::LogError&) {
  } catch (const std::exception& e) {
    touchline::fuzz::fail_with("an exception other than %s: %s", "LogError", e.what());
  } catch (...) {
    check(false);
  }
  return 0;
}
