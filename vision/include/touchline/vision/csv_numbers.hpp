#pragma once
// The small CSV files the calibration commands read: a header line naming the columns,
// then one row of numbers per line; '#' starts a comment, blank lines are skipped. Every
// fault is a std::runtime_error naming the file and line, what was expected and what was
// found.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace touchline::vision {

struct CsvNumbersRow {
  int line = 0;                              // in the file, 1-based
  std::vector<std::optional<double>> cells;  // nullopt: an empty cell
};

// The rows after the header, which must be exactly `columns`. A cell must be empty or a
// positive finite number, and every row must have one cell per column.
std::vector<CsvNumbersRow> read_csv_numbers(const std::filesystem::path& path, const std::vector<std::string>& columns);

}  // namespace touchline::vision
