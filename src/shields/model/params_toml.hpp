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

// A whole TOML document; a syntax error is a shields::Error naming `source_name` and the line.
toml::table parse_toml_document(std::string_view text, const std::string& source_name);

}  // namespace shields
