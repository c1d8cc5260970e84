// libFuzzer target for field files (boards/board.hpp, load_field): the TOML, the field's
// schema, its walls, goals, poles, beacons, corners, coded landmarks and their checks.
//
// Input: the text of a field file.
//
// Checked on every input: loading either gives a field or throws BoardError, nothing else;
// each diagnostic names a file, has a message and a position that is not negative; a field
// that loads is described (`touchline check-field`) and has a positive size.
// Any disagreement is __builtin_trap(), so libFuzzer reports it as a crash.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>

#include "fuzz_files.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/diagnostics.hpp"

namespace boards = touchline::boards;
using touchline::fuzz::check;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const touchline::fuzz::FuzzFiles files;
  const auto path = files.write("field.toml", data, size);
  try {
    const auto field = boards::load_field(path);
    check(!boards::describe_field(field).empty());
    check(std::isfinite(field.length_m) && std::isfinite(field.width_m) && field.length_m > 0.0 && field.width_m > 0.0);
  } catch (const boards::BoardError& e) {
    check(!e.diagnostics().empty());
    for (const auto& d : e.diagnostics()) {
      check(!d.file.empty() && !d.message.empty());
      check(d.position.line >= 0 && d.position.column >= 0);
    }
  } catch (const std::exception& e) {
    touchline::fuzz::fail_with("an exception other than %s: %s", "BoardError", e.what());
  } catch (...) {
    check(false);
  }
  return 0;
}
