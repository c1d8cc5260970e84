#include "touchline/vision/csv_numbers.hpp"

#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace touchline::vision {

std::vector<CsvNumbersRow> read_csv_numbers(const std::filesystem::path& path, const std::vector<std::string>& columns) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot open");
  std::string names;
  for (const auto& c : columns) names += (names.empty() ? "" : ",") + c;
  std::vector<CsvNumbersRow> out;
  std::string line;
  int number = 0;
  bool header = false;
  auto fail = [&](const std::string& what) {
    return std::runtime_error(path.string() + ":" + std::to_string(number) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) {
      const auto a = cell.find_first_not_of(" \t"), b = cell.find_last_not_of(" \t");
      cells.push_back(a == std::string::npos ? "" : cell.substr(a, b - a + 1));
    }
    if (line.back() == ',') cells.push_back("");
    if (!header) {
      if (cells != columns) throw fail("expected the header '" + names + "', found '" + line + "'");
      header = true;
      continue;
    }
    if (cells.size() != columns.size()) {
      throw fail("expected " + std::to_string(columns.size()) + " cells (" + names + "), found " +
                 std::to_string(cells.size()));
    }
    CsvNumbersRow row{number, {}};
    for (const auto& cell : cells) {
      if (cell.empty()) {
        row.cells.emplace_back();
        continue;
      }
      try {
        std::size_t used = 0;
        const double v = std::stod(cell, &used);
        if (used != cell.size() || !(v > 0) || !std::isfinite(v)) throw std::invalid_argument(cell);
        row.cells.emplace_back(v);
      } catch (const std::exception&) {
        throw fail("expected a positive number, found '" + cell + "'");
      }
    }
    out.push_back(std::move(row));
  }
  if (!header) throw fail("empty: expected the header '" + names + "'");
  return out;
}

}  // namespace touchline::vision
