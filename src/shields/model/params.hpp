#pragma once
// The parameter table: every parameter of docs/model.md is declared once here, with its section, default,
// unit, allowed range and documentation. The table drives the TOML parser, validation,
// `shields params` and docs/parameters.md.
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace shields {

enum class ParamKind { Bool, Int, Real, String, RealList };
using ParamValue = std::variant<bool, std::int64_t, double, std::string, std::vector<double>>;

struct ParamSpec {
  std::string section;
  std::string key;
  ParamKind kind;
  ParamValue default_value;
  std::string unit;         // "D_s", "tau_s", "V_s", "g'", "m_s g'", "1", "wall s", ...
  double min;               // numeric range (for Int, Real, RealList entries)
  double max;
  bool min_exclusive;
  bool max_exclusive;
  std::vector<std::string> choices;  // allowed values of a String backed by a registry (empty: any)
  std::string doc;
  std::string reference;    // where docs/model.md or the docs define it
  // Finite-only unless set: a numeric value of +-inf is refused even where the range is unbounded
  // (the range then prints "inf)"); an inf-allowing parameter prints "inf]".
  bool allows_inf = false;
  // Whether the value defines the measurement besides a system's key, so that the analysis never
  // pools runs that differ in it (analysis/sweep_io.cpp): "" no; "all" every run; "coupled" the
  // runs of the coupled fluid; a protocol's name (model/protocol_table.hpp) that protocol's runs.
  std::string measurement = {};

  std::string name() const { return section + "." + key; }
  std::string range_text() const;  // "(0, inf)", "one of: small, mean", ...
};

const char* kind_name(ParamKind kind);
std::string format_value(const ParamValue& value);

// The table, in documentation order.
const std::vector<ParamSpec>& parameter_table();
// nullptr if no such parameter.
const ParamSpec* find_param(std::string_view full_name);
// For a message about an unknown parameter: "did you mean 'NAME'?" with the closest known name
// (edit distance), when one is close, else a pointer to `shields params`.
std::string unknown_param_hint(std::string_view name);

// A complete, validated assignment of every parameter (defaults where not set).
class ParamSet {
 public:
  ParamSet();

  // Parse TOML. Errors (unknown key, wrong type, out of range, syntax) name the file and line.
  static ParamSet from_toml_file(const std::filesystem::path& path);
  static ParamSet from_toml_string(std::string_view text, const std::string& source_name);

  // "section.key=value", value parsed by the parameter's kind (TOML syntax for strings and lists is
  // accepted, bare strings too).
  void set_from_assignment(std::string_view assignment);
  // Validated set; `where` prefixes error messages (e.g. "run.toml:12").
  void set(std::string_view name, ParamValue value, const std::string& where = "");

  bool boolean(std::string_view name) const;
  std::int64_t integer(std::string_view name) const;
  double real(std::string_view name) const;
  const std::string& string(std::string_view name) const;
  const std::vector<double>& real_list(std::string_view name) const;
  const ParamValue& value(std::string_view name) const;
  bool explicitly_set(std::string_view name) const;

  // The resolved configuration, every parameter, as TOML (re-readable by from_toml_string).
  std::string to_toml() const;

  bool operator==(const ParamSet& other) const { return values_ == other.values_; }

 private:
  // One value per row of parameter_table(), in its order (a plan holds one ParamSet per run: a
  // vector, not a map of names, keeps that to a few kB each).
  std::vector<ParamValue> values_;
  std::vector<bool> explicit_;
};

// Check a value against a spec; throws shields::Error naming `where` and the parameter.
ParamValue validate_value(const ParamSpec& spec, ParamValue value, const std::string& where);

}  // namespace shields
