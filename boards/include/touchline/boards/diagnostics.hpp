#pragma once
// Errors in board and field files, each with where it is (file, line, column), what was
// expected and what was found, and a hint where one helps ("did you mean ...?").
// Loading collects every error of a file before it gives up, so one run lists them all.

#include <stdexcept>
#include <string>
#include <vector>

namespace touchline::boards {

struct SourcePosition {
  int line = 0;    // 1-based; 0 when unknown (a key missing from a table has no line)
  int column = 0;
};

struct Diagnostic {
  std::string file;
  SourcePosition position;
  std::string message;
  std::string hint;  // may be empty

  // "file:line:column: error: message (hint)"
  std::string format() const;
};

class Diagnostics {
 public:
  void error(std::string file, SourcePosition pos, std::string message, std::string hint = {});
  bool empty() const { return items_.empty(); }
  const std::vector<Diagnostic>& items() const { return items_; }
  // Throws BoardError with everything collected, if anything was.
  void throw_if_any() const;

 private:
  std::vector<Diagnostic> items_;
};

class BoardError : public std::runtime_error {
 public:
  explicit BoardError(std::vector<Diagnostic> diagnostics);
  const std::vector<Diagnostic>& diagnostics() const { return diagnostics_; }

 private:
  std::vector<Diagnostic> diagnostics_;
};

// The candidate nearest to `word` by edit distance, if it is near enough to be a likely
// typo (at most a third of the word's length, and at least 1 or 2 edits); else "".
std::string nearest_match(const std::string& word, const std::vector<std::string>& candidates);

}  // namespace touchline::boards
