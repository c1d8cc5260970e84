#include "touchline/vision/csv_numbers.hpp"

#include <cctype>
#include <cmath>
#include <fstream>
#include <stdexcept>

namespace touchline::vision {

std::vector<CsvLine> read_csv_lines(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot open");
  std::vector<CsvLine> out;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    CsvLine row{number, line, {}};
    for (std::size_t start = 0;;) {
      const std::size_t comma = std::min(line.find(',', start), line.size());
      const auto a = line.find_first_not_of(" \t", start);
      const auto b = line.find_last_not_of(" \t", comma == 0 ? 0 : comma - 1);
      if (a == std::string::npos || a >= comma || b == std::string::npos || b < a) {
        row.cells.push_back({"", static_cast<int>(start) + 1});
      } else {
        row.cells.push_back({line.substr(a, b - a + 1), static_cast<int>(a) + 1});
      }
      if (comma == line.size()) break;
      start = comma + 1;
    }
    out.push_back(std::move(row));
  }
  return out;
}

std::optional<double> csv_number(const std::string& cell) {
  if (cell.empty()) return std::nullopt;
  try {
    std::size_t used = 0;
    const double v = std::stod(cell, &used);
    if (used != cell.size() || !std::isfinite(v)) return std::nullopt;
    return v;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

std::vector<CsvNumbersRow> read_csv_numbers(const std::filesystem::path& path, const std::vector<std::string>& columns) {
  std::string names;
  for (const auto& c : columns) names += (names.empty() ? "" : ",") + c;
  auto fail = [&](int line, const std::string& what) {
    return std::runtime_error(path.string() + ":" + std::to_string(line) + ": " + what);
  };
  const auto lines = read_csv_lines(path);
  if (lines.empty()) throw std::runtime_error(path.string() + ": empty: expected the header '" + names + "'");
  std::vector<std::string> header;
  for (const auto& cell : lines.front().cells) header.push_back(cell.text);
  if (header != columns) {
    throw fail(lines.front().line, "expected the header '" + names + "', found '" + lines.front().text + "'");
  }
  std::vector<CsvNumbersRow> out;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto& l = lines[i];
    if (l.cells.size() != columns.size()) {
      throw fail(l.line, "expected " + std::to_string(columns.size()) + " cells (" + names + "), found " +
                             std::to_string(l.cells.size()));
    }
    CsvNumbersRow row{l.line, {}};
    for (const auto& cell : l.cells) {
      if (cell.text.empty()) {
        row.cells.emplace_back();
        continue;
      }
      const auto v = csv_number(cell.text);
      if (!v || !(*v > 0)) throw fail(l.line, "expected a positive number, found '" + cell.text + "'");
      row.cells.emplace_back(v);
    }
    out.push_back(std::move(row));
  }
  return out;
}

}  // namespace touchline::vision
