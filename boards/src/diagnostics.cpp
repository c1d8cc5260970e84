#include "touchline/boards/diagnostics.hpp"

#include <algorithm>
#include <sstream>

namespace touchline::boards {

std::string Diagnostic::format() const {
  std::ostringstream out;
  out << file;
  if (position.line > 0) out << ':' << position.line << ':' << position.column;
  out << ": error: " << message;
  if (!hint.empty()) out << " (" << hint << ")";
  return out.str();
}

void Diagnostics::error(std::string file, SourcePosition pos, std::string message, std::string hint) {
  items_.push_back({std::move(file), pos, std::move(message), std::move(hint)});
}

void Diagnostics::throw_if_any() const {
  if (!items_.empty()) throw BoardError(items_);
}

namespace {
std::string join(const std::vector<Diagnostic>& diagnostics) {
  std::string text;
  for (const auto& d : diagnostics) {
    if (!text.empty()) text += '\n';
    text += d.format();
  }
  return text;
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}
}  // namespace

BoardError::BoardError(std::vector<Diagnostic> diagnostics)
    : std::runtime_error(join(diagnostics)), diagnostics_(std::move(diagnostics)) {}

std::string nearest_match(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_distance = static_cast<std::size_t>(-1);
  for (const auto& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_distance) {
      best_distance = d;
      best = c;
    }
  }
  const std::size_t allowed = std::max<std::size_t>(2, word.size() / 3);
  return best_distance <= allowed ? best : std::string{};
}

}  // namespace touchline::boards
