#pragma once
// TOML side of the parameter table, for readers of other TOML files (sweep plans).
#include <string>
#include <string_view>

#include <toml++/toml.h>

#include "shields/model/params.hpp"

namespace shields {

// A TOML value as a ParamValue; its kind is checked against the table by validate_value.
// Errors name `where` (file:line) and the parameter `name`.
ParamValue param_value_from_toml(const toml::node& val, const std::string& name,
                                 const std::string& where);

// Bounds on TOML input, checked before the parser's recursion: dotted keys of at most this many
// parts, arrays and inline tables nested at most this deep.
inline constexpr int max_toml_nesting = 256;
// Throws shields::Error naming `source_name` and the line where `text` passes a bound.
void check_toml_bounds(std::string_view text, const std::string& source_name);

// A whole TOML document (bounds checked first); a syntax error is a shields::Error naming `source_name` and the line.
toml::table parse_toml_document(std::string_view text, const std::string& source_name);

}  // namespace shields
