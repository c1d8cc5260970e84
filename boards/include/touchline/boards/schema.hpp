#pragma once
// The schema language of board and field files: each table lists the keys it accepts,
// with a type, whether it is required, a default, a range and allowed values. Validating
// a TOML table against its keys (src/toml_schema.hpp) yields a ParamSet of typed values
// with their positions; every mismatch becomes a Diagnostic.

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "touchline/boards/diagnostics.hpp"

namespace touchline::boards {

enum class ParamType { boolean, integer, number, string, number_array, point_list, string_array };
std::string_view to_string(ParamType type);

using Point = std::array<double, 2>;
using ParamValue = std::variant<bool, std::int64_t, double, std::string, std::vector<double>, std::vector<Point>,
                                std::vector<std::string>>;

struct ParamSpec {
  std::string key;
  ParamType type = ParamType::number;
  bool required = false;
  std::optional<ParamValue> default_value;
  std::optional<double> min;  // integers, numbers, and each element of an array
  std::optional<double> max;
  std::size_t length = 0;     // number_array: exact length when > 0
  std::vector<std::string> choices;  // string, and each string of a string_array: the allowed values, when not empty
  std::string help;
};

// Builders that keep schema tables short and readable.
ParamSpec required_number(std::string key, double min, double max, std::string help);
ParamSpec optional_number(std::string key, double fallback, double min, double max, std::string help);
ParamSpec required_integer(std::string key, std::int64_t min, std::int64_t max, std::string help);
ParamSpec optional_integer(std::string key, std::int64_t fallback, std::int64_t min, std::int64_t max, std::string help);
ParamSpec required_string(std::string key, std::string help, std::vector<std::string> choices = {});
ParamSpec optional_string(std::string key, std::string fallback, std::string help, std::vector<std::string> choices = {});
ParamSpec optional_boolean(std::string key, bool fallback, std::string help);

class ParamSet {
 public:
  struct Entry {
    ParamValue value;
    SourcePosition position;
    bool defaulted = false;  // filled in from the schema's default
  };

  bool has(const std::string& key) const { return entries_.count(key) != 0; }
  bool boolean(const std::string& key) const { return get<bool>(key); }
  std::int64_t integer(const std::string& key) const { return get<std::int64_t>(key); }
  double number(const std::string& key) const;  // integers convert
  const std::string& string(const std::string& key) const { return get<std::string>(key); }
  const std::vector<double>& numbers(const std::string& key) const { return get<std::vector<double>>(key); }
  const std::vector<Point>& points(const std::string& key) const { return get<std::vector<Point>>(key); }
  const std::vector<std::string>& strings(const std::string& key) const { return get<std::vector<std::string>>(key); }
  SourcePosition position(const std::string& key) const;

  void set(const std::string& key, Entry entry) { entries_[key] = std::move(entry); }
  const std::map<std::string, Entry>& entries() const { return entries_; }

 private:
  template <class T>
  const T& get(const std::string& key) const;
  std::map<std::string, Entry> entries_;
};

// The value as TOML source text ("0.03", "\"sim\"", "[[0.0, 1.0], [1.0, 0.0]]").
std::string to_toml(const ParamValue& value);

}  // namespace touchline::boards
