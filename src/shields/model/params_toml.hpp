#pragma once
// TOML side of the parameter table, for readers of other TOML files (sweep plans).
#include <string>

#include <toml++/toml.h>

#include "shields/model/params.hpp"

namespace shields {

// A TOML value as a ParamValue; its kind is checked against the table by validate_value.
// Errors name `where` (file:line) and the parameter `name`.
ParamValue param_value_from_toml(const toml::node& val, const std::string& name,
                                 const std::string& where);

}  // namespace shields
