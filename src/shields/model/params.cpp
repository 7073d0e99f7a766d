#include "shields/model/params.hpp"
#include "shields/model/params_toml.hpp"
#include "shields/model/param_rows.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "shields/base/error.hpp"
#include "shields/model/options.hpp"
#include "shields/model/spelling.hpp"
#include "shields/base/durable_file.hpp"

namespace shields {

namespace {

std::string where_prefix(const std::string& where) { return where.empty() ? "" : where + ": "; }

// Parse a command-line value by the parameter's kind.
ParamValue parse_assignment_value(const ParamSpec& spec, std::string_view raw,
                                  const std::string& where) {
  std::string text(raw);
  // Reuse TOML's scalar grammar: "x = <value>".
  toml::table doc;
  bool parsed = false;
  check_toml_bounds(text, where.empty() ? spec.name() : where + ": " + spec.name());
  try {
    doc = toml::parse("x = " + text);
    parsed = true;
  } catch (const toml::parse_error&) {
  }
  if (!parsed || !doc.contains("x")) {
    if (spec.kind == ParamKind::String) return text;  // bare string
    throw Error(fmt::format("{}{}: cannot parse value '{}' as {}", where_prefix(where), spec.name(),
                            excerpt(text), kind_name(spec.kind)));
  }
  const toml::node& node = *doc.get("x");
  switch (spec.kind) {
    case ParamKind::Bool:
      if (auto v = node.value_exact<bool>()) return *v;
      break;
    case ParamKind::Int:
      if (auto v = node.value_exact<std::int64_t>()) return *v;
      break;
    case ParamKind::Real:
      if (auto v = node.value<double>()) return *v;
      break;
    case ParamKind::String:
      if (auto v = node.value_exact<std::string>()) return *v;
      return text;
    case ParamKind::RealList:
      if (auto arr = node.as_array()) {
        std::vector<double> out;
        for (const auto& el : *arr) {
          auto v = el.value<double>();
          if (!v) break;
          out.push_back(*v);
        }
        if (out.size() == arr->size()) return out;
      }
      break;
  }
  throw Error(fmt::format("{}{}: expected {}, got '{}'", where_prefix(where), spec.name(),
                          kind_name(spec.kind), text));
}

std::string source_line(const toml::source_region& src, const std::string& source_name) {
  if (src.begin.line == 0) return source_name;
  return fmt::format("{}:{}", source_name, src.begin.line);
}

}  // namespace

const char* kind_name(ParamKind kind) {
  switch (kind) {
    case ParamKind::Bool: return "boolean";
    case ParamKind::Int: return "integer";
    case ParamKind::Real: return "real";
    case ParamKind::String: return "string";
    case ParamKind::RealList: return "list of reals";
  }
  return "?";
}

ParamValue param_value_from_toml(const toml::node& val, const std::string& name,
                                 const std::string& where) {
  if (auto b = val.value_exact<bool>()) return *b;
  if (auto i = val.value_exact<std::int64_t>()) return *i;
  if (auto d = val.value_exact<double>()) return *d;
  if (auto s = val.value_exact<std::string>()) return *s;
  if (auto arr = val.as_array()) {
    // A list of names (output.timeseries_columns = ["t", "mean_vx"]) is the string of the names,
    // space-separated: the form a string parameter that takes names reads.
    if (!arr->empty() && arr->is_homogeneous(toml::node_type::string)) {
      std::string names;
      for (const auto& el : *arr) names += (names.empty() ? "" : " ") + *el.value<std::string>();
      return names;
    }
    std::vector<double> list;
    for (const auto& el : *arr) {
      auto x = el.value<double>();
      if (!x)
        throw Error(fmt::format("{}: {}: expected a list of reals or a list of names", where,
                                name));
      list.push_back(*x);
    }
    return list;
  }
  throw Error(fmt::format("{}: {}: unsupported value type", where, name));
}

std::string format_value(const ParamValue& value) {
  return std::visit(
      [](const auto& v) -> std::string {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, bool>) {
          return v ? "true" : "false";
        } else if constexpr (std::is_same_v<T, std::int64_t>) {
          return std::to_string(v);
        } else if constexpr (std::is_same_v<T, double>) {
          if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
          if (std::isnan(v)) return "nan";
          std::string s = fmt::format("{}", v);  // shortest round-trip representation
          if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
          return s;
        } else if constexpr (std::is_same_v<T, std::string>) {
          std::ostringstream os;
          os << toml::value<std::string>(v);
          return os.str();
        } else {
          std::string s = "[";
          for (std::size_t i = 0; i < v.size(); ++i) {
            if (i) s += ", ";
            s += format_value(ParamValue{v[i]});
          }
          return s + "]";
        }
      },
      value);
}

std::string ParamSpec::range_text() const {
  if (kind == ParamKind::String) {
    if (choices.empty()) return "any string";
    std::string s = "one of:";
    for (const auto& c : choices) s += " " + c;
    return s;
  }
  if (kind == ParamKind::Bool) return "true or false";
  // An integer parameter's bounds as integers (9223372036854775807, not 9.2e+18).
  auto num = [this](double v) {
    if (kind == ParamKind::Int && std::isfinite(v) && std::abs(v) < 9.3e18)
      return fmt::format("{}", static_cast<long long>(v));
    return format_value(ParamValue{v});
  };
  std::string lo = min_exclusive ? "(" : "[";
  std::string hi = (max_exclusive || (std::isinf(max) && !allows_inf)) ? ")" : "]";
  std::string text = lo + num(min) + ", " + num(max) + hi;
  if (kind == ParamKind::RealList) text = "each in " + text;
  return text;
}

const std::vector<ParamSpec>& parameter_table() {
  static const std::vector<ParamSpec> table = build_parameter_table();
  return table;
}

namespace {
// Position of each parameter in parameter_table(), by full name.
const std::map<std::string, std::size_t, std::less<>>& param_index() {
  static const auto index = [] {
    std::map<std::string, std::size_t, std::less<>> m;
    const auto& table = parameter_table();
    for (std::size_t i = 0; i < table.size(); ++i) m.emplace(table[i].name(), i);
    return m;
  }();
  return index;
}
}  // namespace

const ParamSpec* find_param(std::string_view full_name) {
  const auto& index = param_index();
  const auto it = index.find(full_name);
  return it == index.end() ? nullptr : &parameter_table()[it->second];
}

std::string unknown_param_hint(std::string_view name) {
  const std::string_view key = name.substr(name.find('.') + 1);
  // A key of at least 2 L + 2 characters, L the longest parameter name, is more than half its
  // length away from every name and key (an edit distance is at least the difference of the
  // lengths), so the rule below finds nothing close: said without the quadratic distances (a
  // hostile file's 100 kB keys made each unknown key cost seconds).
  static const std::size_t longest = [] {
    std::size_t m = 0;
    for (const auto& p : parameter_table()) m = std::max(m, p.name().size());
    return m;
  }();
  if (key.size() >= 2 * longest + 2) return "no parameter is close to it; `shields params` lists them all";
  const ParamSpec* best = nullptr;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (const auto& p : parameter_table()) {
    // Compare against the full name and against the bare key (a key put in the wrong section).
    std::size_t d = std::min(edit_distance(name, p.name()), edit_distance(key, p.key) + 1);
    if (d < best_d) best_d = d, best = &p;
  }
  // A suggestion only when it is close, key to key: "fluid.foo" is no misspelling of "model.b".
  const std::size_t key_d = best ? edit_distance(key, best->key) : key.size();
  if (!best || key_d >= key.size() || std::min(best_d, key_d) > std::max<std::size_t>(1, key.size() / 2))
    return "no parameter is close to it; `shields params` lists them all";
  return fmt::format("did you mean '{}'?", best->name());
}

ParamValue validate_value(const ParamSpec& spec, ParamValue value, const std::string& where) {
  const std::string pre = where_prefix(where) + spec.name();
  // Integers are accepted where reals are expected.
  if (spec.kind == ParamKind::Real && std::holds_alternative<std::int64_t>(value))
    value = static_cast<double>(std::get<std::int64_t>(value));
  if (spec.kind == ParamKind::Int && std::holds_alternative<double>(value)) {
    double d = std::get<double>(value);
    if (std::floor(d) != d || std::abs(d) > 9.0e18)
      throw Error(fmt::format("{}: expected an integer, got {}", pre, format_value(value)));
    value = static_cast<std::int64_t>(d);
  }
  const bool kind_ok =
      (spec.kind == ParamKind::Bool && std::holds_alternative<bool>(value)) ||
      (spec.kind == ParamKind::Int && std::holds_alternative<std::int64_t>(value)) ||
      (spec.kind == ParamKind::Real && std::holds_alternative<double>(value)) ||
      (spec.kind == ParamKind::String && std::holds_alternative<std::string>(value)) ||
      (spec.kind == ParamKind::RealList && std::holds_alternative<std::vector<double>>(value));
  if (!kind_ok)
    throw Error(fmt::format("{}: expected {}, got {}", pre, kind_name(spec.kind),
                            excerpt(format_value(value))));
  auto check_number = [&](double v) {
    if (std::isinf(v) && !spec.allows_inf)
      throw Error(fmt::format("{}: value {} is out of range {}: this parameter must be finite", pre,
                              format_value(ParamValue{v}), spec.range_text()));
    bool ok = !std::isnan(v) && (spec.min_exclusive ? v > spec.min : v >= spec.min) &&
              (spec.max_exclusive ? v < spec.max : v <= spec.max);
    if (!ok)
      throw Error(fmt::format("{}: value {} is out of range {}", pre, format_value(ParamValue{v}),
                              spec.range_text()));
  };
  if (auto* d = std::get_if<double>(&value)) check_number(*d);
  if (auto* i = std::get_if<std::int64_t>(&value)) check_number(static_cast<double>(*i));
  if (auto* l = std::get_if<std::vector<double>>(&value))
    for (double v : *l) check_number(v);
  if (auto* s = std::get_if<std::string>(&value); s && !spec.choices.empty()) {
    if (std::find(spec.choices.begin(), spec.choices.end(), *s) == spec.choices.end())
      throw Error(fmt::format("{}: '{}' is not {}", pre, excerpt(*s), spec.range_text()));
  }
  return value;
}

ParamSet::ParamSet() : explicit_(parameter_table().size(), false) {
  values_.reserve(parameter_table().size());
  for (const auto& p : parameter_table()) values_.push_back(p.default_value);
}

void ParamSet::set(std::string_view name, ParamValue value, const std::string& where) {
  const ParamSpec* spec = find_param(name);
  if (!spec)
    throw Error(fmt::format("{}unknown parameter '{}' ({})", where_prefix(where),
                            excerpt(name), unknown_param_hint(name)));
  const auto i = static_cast<std::size_t>(spec - parameter_table().data());
  values_[i] = validate_value(*spec, std::move(value), where);
  explicit_[i] = true;
}

void ParamSet::set_from_assignment(std::string_view assignment) {
  // One assignment per --set: a second line would be parsed as TOML and silently dropped.
  if (assignment.find_first_of("\n\r") != std::string_view::npos)
    throw Error(fmt::format("--set '{}': one section.key=value per --set (the value spans lines)",
                            excerpt(assignment)));
  auto eq = assignment.find('=');
  if (eq == std::string_view::npos)
    throw Error(fmt::format("--set '{}': expected section.key=value", excerpt(assignment)));
  std::string name(assignment.substr(0, eq));
  std::string raw(assignment.substr(eq + 1));
  auto trim = [](std::string& s) {
    s.erase(0, s.find_first_not_of(" \t"));
    s.erase(s.find_last_not_of(" \t") + 1);
  };
  trim(name);
  trim(raw);
  const ParamSpec* spec = find_param(name);
  if (!spec)
    throw Error(fmt::format("--set: unknown parameter '{}' ({})", excerpt(name),
                            unknown_param_hint(name)));
  set(name, parse_assignment_value(*spec, raw, "--set"), "--set");
}

ParamSet ParamSet::from_toml_file(const std::filesystem::path& path) {
  return from_toml_string(read_input_file(path, "configuration"), path.string());
}

void check_toml_bounds(std::string_view text, const std::string& source_name) {
  // A scan of the text before the parser (whose recursion is as deep as the nesting): quoted
  // strings and comments skipped, dotted-key chains ("a.b.c", also quoted parts) and open
  // brackets counted (README "Failure behaviour").
  int line = 1, depth = 0, parts = 0;
  bool after_dot = false;
  auto fail = [&](const std::string& what) {
    throw Error(fmt::format("{}:{}: {} (at most {}): refusing to parse", source_name, line, what,
                            max_toml_nesting));
  };
  auto segment = [&] {
    parts = after_dot ? parts + 1 : 1;
    after_dot = false;
    if (parts > max_toml_nesting) fail("a key or value of more dotted parts than allowed");
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') ++line;
    if (c == '#') {
      while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
    } else if (c == '"' || c == '\'') {
      const bool triple = text.substr(i, 3) == std::string(3, c);
      std::size_t j = i + (triple ? 3 : 1);
      for (; j < text.size(); ++j) {
        if (text[j] == '\n') ++line;
        if (c == '"' && text[j] == '\\') { ++j; continue; }
        if (text[j] == c && (!triple || text.substr(j, 3) == std::string(3, c))) break;
      }
      i = triple ? std::min(text.size(), j + 2) : j;
      segment();
    } else if (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '+') {
      while (i + 1 < text.size() && (std::isalnum(static_cast<unsigned char>(text[i + 1])) ||
                                     text[i + 1] == '_' || text[i + 1] == '-' || text[i + 1] == '+'))
        ++i;
      segment();
    } else if (c == '.') {
      after_dot = parts > 0;
    } else if (c == '[' || c == '{') {
      if (++depth > max_toml_nesting) fail("arrays or tables nested deeper than allowed");
      parts = 0, after_dot = false;
    } else if (c == ']' || c == '}') {
      depth = std::max(0, depth - 1);
      parts = 0, after_dot = false;
    } else if (c != ' ' && c != '\t') {
      parts = 0, after_dot = false;
    }
  }
}

toml::table parse_toml_document(std::string_view text, const std::string& source_name) {
  check_toml_bounds(text, source_name);
  try {
    return toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    throw Error(fmt::format("{}:{}: TOML syntax error: {}", source_name, e.source().begin.line,
                            e.description()));
  }
}

ParamSet ParamSet::from_toml_string(std::string_view text, const std::string& source_name) {
  const toml::table doc = parse_toml_document(text, source_name);
  ParamSet set;
  for (const auto& [section, node] : doc) {
    const auto* table = node.as_table();
    if (!table)
      throw Error(fmt::format("{}: '{}' must be a section ([{}]) of key = value lines",
                              source_line(node.source(), source_name), section.str(),
                              section.str()));
    for (const auto& [key, val] : *table) {
      std::string name = std::string(section.str()) + "." + std::string(key.str());
      std::string where = source_line(val.source(), source_name);
      if (!find_param(name))
        throw Error(fmt::format("{}: unknown parameter '{}' ({})", where, excerpt(name),
                                unknown_param_hint(name)));
      set.set(name, param_value_from_toml(val, name, where), where);
    }
  }
  return set;
}

const ParamValue& ParamSet::value(std::string_view name) const {
  const auto& index = param_index();
  const auto it = index.find(name);
  if (it == index.end()) throw std::logic_error("no parameter named " + std::string(name));
  return values_[it->second];
}
bool ParamSet::explicitly_set(std::string_view name) const {
  const auto& index = param_index();
  const auto it = index.find(name);
  return it != index.end() && explicit_[it->second];
}
bool ParamSet::boolean(std::string_view name) const { return std::get<bool>(value(name)); }
std::int64_t ParamSet::integer(std::string_view name) const {
  return std::get<std::int64_t>(value(name));
}
double ParamSet::real(std::string_view name) const { return std::get<double>(value(name)); }
const std::string& ParamSet::string(std::string_view name) const {
  return std::get<std::string>(value(name));
}
const std::vector<double>& ParamSet::real_list(std::string_view name) const {
  return std::get<std::vector<double>>(value(name));
}

std::string ParamSet::to_toml() const {
  std::string out = "# shields resolved configuration: every parameter, defaults included\n";
  std::string section;
  for (const auto& p : parameter_table()) {
    if (p.section != section) {
      section = p.section;
      out += "\n[" + section + "]\n";
    }
    out += fmt::format("{} = {}\n", p.key, format_value(value(p.name())));
  }
  return out;
}

}  // namespace shields
