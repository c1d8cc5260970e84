// libFuzzer target for board files (boards/board.hpp): the TOML, the schema of every
// section, the registry's backends and their checks, the schedule, the field it names.
//
// Input: the text of a board file, loaded from a directory where the shipped fields,
// calibrations and paths are at the names the shipped boards use.
//
// Checked on every input: loading either gives a board or throws BoardError, nothing else
// (no std::out_of_range, no bad_variant_access, no toml++ exception leaking through); each
// of the error's diagnostics names a file, has a message, and a line and column that are
// not negative; a board that loads can be described (`touchline check-board`) and the
// description loads again, to the same devices and tasks.
// Any disagreement is __builtin_trap(), so libFuzzer reports it as a crash.

#include <cstddef>
#include <cstdint>
#include <exception>

#include "fuzz_files.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/boards/diagnostics.hpp"

namespace boards = touchline::boards;
using touchline::fuzz::check;

namespace {

bool same_shape(const boards::Board& a, const boards::Board& b) {
  if (a.devices.size() != b.devices.size() || a.tasks.size() != b.tasks.size()) return false;
  for (const auto& [role, spec] : a.devices) {
    const auto* other = b.device(role);
    if (other == nullptr || other->backend != spec.backend) return false;
  }
  for (const auto& t : a.tasks) {
    const auto* other = b.task(t.name);
    if (other == nullptr || other->divisor != t.divisor || other->offset != t.offset) return false;
  }
  return true;
}

void check_error(const boards::BoardError& e) {
  check(!e.diagnostics().empty());
  for (const auto& d : e.diagnostics()) {
    check(!d.file.empty());
    check(!d.message.empty());
    check(d.position.line >= 0 && d.position.column >= 0);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const touchline::fuzz::FuzzFiles files;
  const auto path = files.write("board.toml", data, size);
  try {
    const auto board = boards::load_board(path);
    const auto text = boards::describe_board(board);
    const auto again_path = files.write("described.toml", reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
    try {
      check(same_shape(board, boards::load_board(again_path)));
    } catch (const boards::BoardError&) {
      check(false);  // what check-board prints must load
    }
  } catch (const boards::BoardError& e) {
    check_error(e);
  } catch (const std::exception& e) {
    touchline::fuzz::fail_with("an exception other than %s: %s", "BoardError", e.what());
  } catch (...) {
    check(false);
  }
  return 0;
}
