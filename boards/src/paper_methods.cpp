#include "paper_methods.hpp"

#include "ersow_config.hpp"
#include "touchline/boards/diagnostics.hpp"

namespace touchline::boards {

const std::vector<std::string>& paper_method_names() {
  static const std::vector<std::string> names = {"ersow"};
  return names;
}

std::unique_ptr<localization::PaperMethod> make_paper_method(const Board& board, const std::string& name) {
  if (name == "ersow") return make_ersow_method(board);
  throw BoardError({Diagnostic{board.file, board.localization.position("compare"),
                               "compare: no paper method is called '" + name + "'", {}}});
}

}  // namespace touchline::boards
