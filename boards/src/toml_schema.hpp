#pragma once
// Validation of a TOML table against a schema (private to boards/: only this library
// parses TOML).

#include <span>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "touchline/boards/diagnostics.hpp"
#include "touchline/boards/schema.hpp"

namespace touchline::boards {

SourcePosition position_of(const toml::source_region& region);

// Validates the keys of `table` named in `specs`, into `out`. Keys not in `specs` and not
// in `other_keys` are reported as unknown, with the nearest valid key as a hint.
// `where` names the table in messages ("[devices.drive]").
void validate_table(const toml::table& table, std::span<const ParamSpec> specs,
                    const std::vector<std::string>& other_keys, const std::string& file, const std::string& where,
                    Diagnostics& diagnostics, ParamSet& out);

// Reports every key of `table` that is not in `allowed` (with the nearest as a hint).
// Returns the keys it suggested, so that a typo is not reported twice (as an unknown key
// and as the missing key it was meant to be).
std::vector<std::string> check_known_keys(const toml::table& table, const std::vector<std::string>& allowed, const std::string& file,
                      const std::string& where, Diagnostics& diagnostics);

// A sub-table by key: nullptr if absent; a Diagnostic (and nullptr) if it is not a table.
const toml::table* subtable(const toml::table& parent, std::string_view key, const std::string& file,
                            const std::string& where, Diagnostics& diagnostics);

// "a string", "an integer", ... for messages.
std::string describe(toml::node_type type);

}  // namespace touchline::boards
