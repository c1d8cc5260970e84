#pragma once
// The small CSV files the calibration commands and route files read: one row of numbers
// per line; '#' starts a comment, blank lines are skipped. read_csv_lines() splits a file
// into trimmed cells with their line and column, for a reader with its own rules and
// messages (boards/route_file.hpp); read_csv_numbers() is the calibration tables' reader:
// a header line naming the columns, then positive numbers. Every fault is a
// std::runtime_error naming the file and line, what was expected and what was found.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace touchline::vision {

struct CsvCell {
  std::string text;  // trimmed of spaces and tabs
  int column = 0;    // 1-based, of its first character (where it starts, when empty)
};

struct CsvLine {
  int line = 0;          // in the file, 1-based
  std::string text;      // the line, its comment cut and trailing spaces trimmed
  std::vector<CsvCell> cells;
};

// Every line with something on it besides a comment, split at commas. Throws
// std::runtime_error when the file cannot be read.
std::vector<CsvLine> read_csv_lines(const std::filesystem::path& path);

// The cell as a finite number that fills all of it ("1.5", "-2e-3"); nullopt otherwise
// ("", "1.5m", "nan").
std::optional<double> csv_number(const std::string& cell);

struct CsvNumbersRow {
  int line = 0;                              // in the file, 1-based
  std::vector<std::optional<double>> cells;  // nullopt: an empty cell
};

// The rows after the header, which must be exactly `columns`. A cell must be empty or a
// positive finite number, and every row must have one cell per column.
std::vector<CsvNumbersRow> read_csv_numbers(const std::filesystem::path& path, const std::vector<std::string>& columns);

}  // namespace touchline::vision
