#pragma once
// The builders of parameter rows (ParamSpec, model/params.hpp): the rows of the table
// (model/param_rows.cpp) and the rows a protocol declares in its row of the protocol table
// (model/protocol_table.hpp) are written with them.
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "shields/model/params.hpp"

namespace shields::param_rows {

inline constexpr double inf = std::numeric_limits<double>::infinity();

inline ParamSpec real(std::string section, std::string key, double def, std::string unit,
                      double lo, double hi, bool lo_open, std::string doc, std::string ref) {
  return ParamSpec{std::move(section), std::move(key), ParamKind::Real, def, std::move(unit), lo,
                   hi, lo_open, false, {}, std::move(doc), std::move(ref)};
}
inline ParamSpec integer(std::string section, std::string key, std::int64_t def, double lo,
                         double hi, std::string doc, std::string ref) {
  return ParamSpec{std::move(section), std::move(key), ParamKind::Int, def, "1", lo, hi, false,
                   false, {}, std::move(doc), std::move(ref)};
}
inline ParamSpec choice(std::string section, std::string key, std::string def,
                        std::vector<std::string> choices, std::string doc, std::string ref) {
  return ParamSpec{std::move(section), std::move(key), ParamKind::String, std::move(def), "-", 0, 0,
                   false, false, std::move(choices), std::move(doc), std::move(ref)};
}
inline ParamSpec text(std::string section, std::string key, std::string def, std::string doc,
                      std::string ref) {
  return ParamSpec{std::move(section), std::move(key), ParamKind::String, std::move(def), "-", 0, 0,
                   false, false, {}, std::move(doc), std::move(ref)};
}
// A row that defines the measurement (ParamSpec::measurement).
inline ParamSpec measured(ParamSpec spec, std::string which) {
  spec.measurement = std::move(which);
  return spec;
}

inline ParamSpec real_list(std::string section, std::string key, std::string unit, double lo,
                           std::string doc, std::string ref) {
  return ParamSpec{std::move(section), std::move(key), ParamKind::RealList, std::vector<double>{},
                   std::move(unit), lo, inf, false, false, {}, std::move(doc), std::move(ref)};
}

}  // namespace shields::param_rows
