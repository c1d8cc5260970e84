#include "paper_methods.hpp"

#include "touchline/boards/diagnostics.hpp"

namespace touchline::boards {

const std::vector<std::string>& paper_method_names() {
  static const std::vector<std::string> names = {};
  return names;
}

std::unique_ptr<localization::PaperMethod> make_paper_method(const Board& board, const std::string& name) {
  throw BoardError({Diagnostic{board.file, board.localization.position("compare"),
                               "compare: no paper method is called '" + name + "'", {}}});
}

}  // namespace touchline::boards
