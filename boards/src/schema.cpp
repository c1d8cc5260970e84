#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "toml_schema.hpp"

namespace touchline::boards {

std::string_view to_string(ParamType type) {
  switch (type) {
    case ParamType::boolean: return "a boolean";
    case ParamType::integer: return "an integer";
    case ParamType::number: return "a number";
    case ParamType::string: return "a string";
    case ParamType::number_array: return "an array of numbers";
    case ParamType::point_list: return "an array of [x, y] points";
    case ParamType::string_array: return "an array of strings";
  }
  return "a value";
}

std::string describe(toml::node_type type) {
  switch (type) {
    case toml::node_type::none: return "nothing";
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a floating-point number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
  }
  return "a value";
}

SourcePosition position_of(const toml::source_region& region) {
  return {static_cast<int>(region.begin.line), static_cast<int>(region.begin.column)};
}

ParamSpec required_number(std::string key, double min, double max, std::string help) {
  return {std::move(key), ParamType::number, true, std::nullopt, min, max, 0, {}, std::move(help)};
}
ParamSpec optional_number(std::string key, double fallback, double min, double max, std::string help) {
  return {std::move(key), ParamType::number, false, ParamValue(fallback), min, max, 0, {}, std::move(help)};
}
ParamSpec required_integer(std::string key, std::int64_t min, std::int64_t max, std::string help) {
  return {std::move(key), ParamType::integer, true, std::nullopt, static_cast<double>(min), static_cast<double>(max), 0,
          {}, std::move(help)};
}
ParamSpec optional_integer(std::string key, std::int64_t fallback, std::int64_t min, std::int64_t max,
                           std::string help) {
  return {std::move(key), ParamType::integer, false, ParamValue(fallback), static_cast<double>(min),
          static_cast<double>(max), 0, {}, std::move(help)};
}
ParamSpec required_string(std::string key, std::string help, std::vector<std::string> choices) {
  return {std::move(key), ParamType::string, true, std::nullopt, std::nullopt, std::nullopt, 0, std::move(choices),
          std::move(help)};
}
ParamSpec optional_string(std::string key, std::string fallback, std::string help, std::vector<std::string> choices) {
  return {std::move(key), ParamType::string, false, ParamValue(std::move(fallback)), std::nullopt, std::nullopt, 0,
          std::move(choices), std::move(help)};
}

ParamSpec optional_boolean(std::string key, bool fallback, std::string help) {
  return {std::move(key), ParamType::boolean, false, ParamValue(fallback), std::nullopt, std::nullopt, 0, {}, std::move(help)};
}

double ParamSet::number(const std::string& key) const {
  const auto& e = entries_.at(key);
  if (const auto* i = std::get_if<std::int64_t>(&e.value)) return static_cast<double>(*i);
  return std::get<double>(e.value);
}

SourcePosition ParamSet::position(const std::string& key) const {
  auto it = entries_.find(key);
  return it == entries_.end() ? SourcePosition{} : it->second.position;
}

template <class T>
const T& ParamSet::get(const std::string& key) const {
  auto it = entries_.find(key);
  if (it == entries_.end()) throw std::logic_error("board parameter '" + key + "' was not validated");
  return std::get<T>(it->second.value);
}
template const bool& ParamSet::get<bool>(const std::string&) const;
template const std::int64_t& ParamSet::get<std::int64_t>(const std::string&) const;
template const std::string& ParamSet::get<std::string>(const std::string&) const;
template const std::vector<double>& ParamSet::get<std::vector<double>>(const std::string&) const;
template const std::vector<Point>& ParamSet::get<std::vector<Point>>(const std::string&) const;
template const std::vector<std::string>& ParamSet::get<std::vector<std::string>>(const std::string&) const;

namespace {

std::string format_number(double v) {
  std::ostringstream out;
  out.precision(15);
  out << v;
  std::string s = out.str();
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // stays a float in TOML
  return s;
}

std::string range_text(const ParamSpec& spec) {
  std::ostringstream out;
  out.precision(10);
  if (spec.min && spec.max) {
    out << "between " << *spec.min << " and " << *spec.max;
  } else if (spec.min) {
    out << "at least " << *spec.min;
  } else if (spec.max) {
    out << "at most " << *spec.max;
  }
  return out.str();
}

struct Checker {
  const std::string& file;
  const std::string& where;
  Diagnostics& diagnostics;

  void wrong_type(const ParamSpec& spec, const toml::node& node) {
    diagnostics.error(file, position_of(node.source()),
                      "'" + spec.key + "' in " + where + " must be " + std::string(to_string(spec.type)) + ", found " +
                          describe(node.type()),
                      spec.help);
  }

  bool in_range(const ParamSpec& spec, const toml::node& node, double v, const std::string& what) {
    if (std::isfinite(v) && (!spec.min || v >= *spec.min) && (!spec.max || v <= *spec.max)) return true;
    std::ostringstream found;
    found.precision(10);
    found << v;
    diagnostics.error(file, position_of(node.source()),
                      what + " in " + where + " must be " + range_text(spec) + ", found " + found.str(), spec.help);
    return false;
  }

  // A number, or an integer where a number is asked; nullopt (reported) otherwise.
  std::optional<double> number(const ParamSpec& spec, const toml::node& node, const std::string& what) {
    if (auto f = node.value_exact<double>()) return in_range(spec, node, *f, what) ? f : std::nullopt;
    if (auto i = node.value_exact<std::int64_t>()) {
      const auto d = static_cast<double>(*i);
      return in_range(spec, node, d, what) ? std::optional<double>(d) : std::nullopt;
    }
    diagnostics.error(file, position_of(node.source()),
                      what + " in " + where + " must be a number, found " + describe(node.type()), spec.help);
    return std::nullopt;
  }

  std::optional<ParamValue> check(const ParamSpec& spec, const toml::node& node) {
    const std::string what = "'" + spec.key + "'";
    switch (spec.type) {
      case ParamType::boolean:
        if (auto b = node.value_exact<bool>()) return ParamValue(*b);
        wrong_type(spec, node);
        return std::nullopt;
      case ParamType::integer: {
        auto i = node.value_exact<std::int64_t>();
        if (!i) {
          wrong_type(spec, node);
          return std::nullopt;
        }
        if (!in_range(spec, node, static_cast<double>(*i), what)) return std::nullopt;
        return ParamValue(*i);
      }
      case ParamType::number: {
        if (!node.is_number()) {
          wrong_type(spec, node);
          return std::nullopt;
        }
        auto d = number(spec, node, what);
        return d ? std::optional<ParamValue>(*d) : std::nullopt;
      }
      case ParamType::string: {
        auto s = node.value_exact<std::string>();
        if (!s) {
          wrong_type(spec, node);
          return std::nullopt;
        }
        if (!spec.choices.empty() && std::find(spec.choices.begin(), spec.choices.end(), *s) == spec.choices.end()) {
          std::string list;
          for (const auto& c : spec.choices) list += (list.empty() ? "'" : ", '") + c + "'";
          const std::string near = nearest_match(*s, spec.choices);
          diagnostics.error(file, position_of(node.source()),
                            what + " in " + where + " must be one of " + list + ", found '" + *s + "'",
                            near.empty() ? spec.help : "did you mean '" + near + "'?");
          return std::nullopt;
        }
        return ParamValue(*s);
      }
      case ParamType::number_array: return number_array(spec, node, what);
      case ParamType::point_list: return point_list(spec, node, what);
      case ParamType::string_array: {
        const auto* arr = node.as_array();
        if (!arr) {
          wrong_type(spec, node);
          return std::nullopt;
        }
        std::vector<std::string> out;
        bool good = true;
        for (std::size_t i = 0; i < arr->size(); ++i) {
          auto s = (*arr)[i].value_exact<std::string>();
          if (!s) {
            diagnostics.error(file, position_of((*arr)[i].source()),
                              what + "[" + std::to_string(i) + "] in " + where + " must be a string, found " +
                                  describe((*arr)[i].type()));
            good = false;
          } else if (!spec.choices.empty() && std::find(spec.choices.begin(), spec.choices.end(), *s) == spec.choices.end()) {
            std::string list;
            for (const auto& c : spec.choices) list += (list.empty() ? "'" : ", '") + c + "'";
            const std::string near = nearest_match(*s, spec.choices);
            diagnostics.error(file, position_of((*arr)[i].source()),
                              what + "[" + std::to_string(i) + "] in " + where + " must be one of " + list + ", found '" +
                                  *s + "'",
                              near.empty() ? spec.help : "did you mean '" + near + "'?");
            good = false;
          } else {
            out.push_back(*s);
          }
        }
        if (good && out.empty() && spec.required) {
          diagnostics.error(file, position_of(node.source()), what + " in " + where + " must not be empty", spec.help);
          return std::nullopt;
        }
        return good ? std::optional<ParamValue>(std::move(out)) : std::nullopt;
      }
    }
    return std::nullopt;
  }

  std::optional<ParamValue> number_array(const ParamSpec& spec, const toml::node& node, const std::string& what) {
    const auto* arr = node.as_array();
    if (!arr) {
      wrong_type(spec, node);
      return std::nullopt;
    }
    if (spec.length > 0 && arr->size() != spec.length) {
      diagnostics.error(file, position_of(node.source()),
                        what + " in " + where + " must have " + std::to_string(spec.length) + " numbers, found " +
                            std::to_string(arr->size()),
                        spec.help);
      return std::nullopt;
    }
    std::vector<double> out;
    bool good = true;
    for (std::size_t i = 0; i < arr->size(); ++i) {
      auto d = number(spec, (*arr)[i], what + "[" + std::to_string(i) + "]");
      if (d) out.push_back(*d); else good = false;
    }
    return good ? std::optional<ParamValue>(std::move(out)) : std::nullopt;
  }

  std::optional<ParamValue> point_list(const ParamSpec& spec, const toml::node& node, const std::string& what) {
    const auto* arr = node.as_array();
    if (!arr) {
      wrong_type(spec, node);
      return std::nullopt;
    }
    std::vector<Point> out;
    bool good = true;
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const std::string item = what + "[" + std::to_string(i) + "]";
      const auto* p = (*arr)[i].as_array();
      if (!p || p->size() != 2) {
        diagnostics.error(file, position_of((*arr)[i].source()),
                          item + " in " + where + " must be a point [x, y], found " +
                              (p ? "an array of " + std::to_string(p->size()) : describe((*arr)[i].type())),
                          spec.help);
        good = false;
        continue;
      }
      auto x = number(spec, (*p)[0], item + "[0]");
      auto y = number(spec, (*p)[1], item + "[1]");
      if (x && y) out.push_back({*x, *y}); else good = false;
    }
    return good ? std::optional<ParamValue>(std::move(out)) : std::nullopt;
  }
};

}  // namespace

std::vector<std::string> check_known_keys(const toml::table& table, const std::vector<std::string>& allowed,
                                          const std::string& file, const std::string& where, Diagnostics& diagnostics) {
  std::vector<std::string> suggested;
  for (const auto& [key, node] : table) {
    const std::string name(key.str());
    if (std::find(allowed.begin(), allowed.end(), name) != allowed.end()) continue;
    const std::string near = nearest_match(name, allowed);
    std::string hint;
    if (!near.empty()) {
      hint = "did you mean '" + near + "'?";
      suggested.push_back(near);
    } else if (!allowed.empty()) {
      hint = "valid keys:";
      for (const auto& a : allowed) hint += " " + a;
    }
    const auto pos = key.source().begin.line > 0 ? position_of(key.source()) : position_of(node.source());
    diagnostics.error(file, pos, "unknown key '" + name + "' in " + where, hint);
  }
  return suggested;
}

void validate_table(const toml::table& table, std::span<const ParamSpec> specs,
                    const std::vector<std::string>& other_keys, const std::string& file, const std::string& where,
                    Diagnostics& diagnostics, ParamSet& out) {
  std::vector<std::string> allowed = other_keys;
  for (const auto& s : specs) allowed.push_back(s.key);
  const auto suggested = check_known_keys(table, allowed, file, where, diagnostics);

  Checker checker{file, where, diagnostics};
  for (const auto& spec : specs) {
    const toml::node* node = table.get(spec.key);
    if (node == nullptr) {
      if (spec.default_value) {
        out.set(spec.key, {*spec.default_value, {}, true});
      } else if (spec.required && std::find(suggested.begin(), suggested.end(), spec.key) == suggested.end()) {
        diagnostics.error(file, position_of(table.source()),
                          where + " is missing '" + spec.key + "' (" + std::string(to_string(spec.type)) + ")",
                          spec.help);
      }
      continue;
    }
    if (auto value = checker.check(spec, *node)) out.set(spec.key, {std::move(*value), position_of(node->source()), false});
  }
}

const toml::table* subtable(const toml::table& parent, std::string_view key, const std::string& file,
                            const std::string& where, Diagnostics& diagnostics) {
  const toml::node* node = parent.get(key);
  if (node == nullptr) return nullptr;
  if (const auto* t = node->as_table()) return t;
  diagnostics.error(file, position_of(node->source()),
                    "'" + std::string(key) + "' in " + where + " must be a table, found " + describe(node->type()));
  return nullptr;
}

std::string to_toml(const ParamValue& value) {
  struct Visitor {
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(std::int64_t i) const { return std::to_string(i); }
    std::string operator()(double d) const { return format_number(d); }
    std::string operator()(const std::string& s) const { return toml_quote(s); }
    std::string operator()(const std::vector<double>& v) const {
      std::string out = "[";
      for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + format_number(v[i]);
      return out + "]";
    }
    std::string operator()(const std::vector<Point>& v) const {
      std::string out = "[";
      for (std::size_t i = 0; i < v.size(); ++i) {
        out += (i ? ", [" : "[") + format_number(v[i][0]) + ", " + format_number(v[i][1]) + "]";
      }
      return out + "]";
    }
    std::string operator()(const std::vector<std::string>& v) const {
      std::string out = "[";
      for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + toml_quote(v[i]);
      return out + "]";
    }
    // A TOML basic string: double quotes, with backslash escapes.
    static std::string toml_quote(const std::string& s) {
      std::string out = "\"";
      for (const char c : s) {
        switch (c) {
          case '"': out += "\\\""; break;
          case '\\': out += "\\\\"; break;
          case '\n': out += "\\n"; break;
          case '\t': out += "\\t"; break;
          default:
            if (static_cast<unsigned char>(c) < 0x20) {
              char buf[8];
              std::snprintf(buf, sizeof buf, "\\u%04X", static_cast<unsigned>(c));
              out += buf;
            } else {
              out += c;
            }
        }
      }
      return out + "\"";
    }
  };
  return std::visit(Visitor{}, value);
}

}  // namespace touchline::boards
