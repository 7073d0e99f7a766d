// The rows of the parameter table (param_rows.cpp), for parameter_table() in params.cpp alone.
#pragma once
#include <vector>

#include "shields/model/params.hpp"

namespace shields {

// Every parameter's row, section by section, in the order `shields params` lists them.
std::vector<ParamSpec> build_parameter_table();

}  // namespace shields
