#include "shields/sweep/plan.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "shields/model/params_toml.hpp"

#include "shields/base/error.hpp"
#include "shields/model/options.hpp"
#include "shields/model/spelling.hpp"
#include "shields/run/registry.hpp"
#include "shields/base/durable_file.hpp"
#include "shields/sweep/hash.hpp"

namespace shields::sweep {

namespace {

// Function-local statics, not namespace-scope objects: plans may be parsed during static
// initialisation (a driver started from a static initialiser, as in the tests).
const std::set<std::string>& param_sections() {
  static const std::set<std::string> s = {"system", "model", "fluid", "run", "output"};
  return s;
}
const std::vector<std::string>& top_level_keys() {
  static const std::vector<std::string> k = {"base",  "sweep", "axis", "chain",  "system",
                                             "model", "fluid", "run",  "output"};
  return k;
}

std::string at(const std::string& file, const toml::node& node) {
  const auto line = node.source().begin.line;
  return line ? fmt::format("{}:{}", file, line) : file;
}

void check_keys(const toml::table& table, const std::vector<std::string>& allowed,
                const std::string& file, const std::string& context) {
  for (const auto& [key, node] : table) {
    std::string k(key.str());
    if (std::find(allowed.begin(), allowed.end(), k) == allowed.end())
      throw Error(fmt::format("{}: unknown key '{}' in {} ({})", at(file, node), k,
                              context, closest_name(k, allowed)));
  }
}

double number(const toml::table& t, const char* key, const std::string& file,
              const std::string& context) {
  const toml::node* n = t.get(key);
  if (!n) throw Error(fmt::format("{}: {} needs '{}'", at(file, t), context, key));
  auto v = n->value<double>();
  if (!v) throw Error(fmt::format("{}: {}.{} must be a number", at(file, *n), context, key));
  return *v;
}

// Twelve significant digits: ranges give 0.2, not 0.20000000000000004, in every run id and table.
double tidy(double v) { return std::stod(fmt::format("{:.12g}", v)); }

std::vector<ParamValue> range_values(const toml::node& node, bool logarithmic,
                                     const ParamSpec& spec, const std::string& file,
                                     const std::string& context) {
  const auto* t = node.as_table();
  if (!t)
    throw Error(fmt::format("{}: {} must be a table {{ from = .., to = .., count = .. }}",
                            at(file, node), context));
  check_keys(*t, {"from", "to", "count"}, file, context);
  const double from = number(*t, "from", file, context);
  const double to = number(*t, "to", file, context);
  const double count_d = number(*t, "count", file, context);
  if (count_d < 1 || std::floor(count_d) != count_d || count_d > max_axis_count)
    throw Error(fmt::format("{}: {}.count must be a whole number in [1, {}], got {}", at(file, *t),
                            context, max_axis_count, count_d));
  const auto count = static_cast<std::size_t>(count_d);
  if (logarithmic && (from <= 0 || to <= 0))
    throw Error(fmt::format("{}: {}: a log range needs from > 0 and to > 0", at(file, *t),
                            context));
  if (spec.kind != ParamKind::Real && spec.kind != ParamKind::Int)
    throw Error(fmt::format("{}: {}: a range needs a numeric parameter, {} is {}", at(file, *t),
                            context, spec.name(), kind_name(spec.kind)));
  std::vector<ParamValue> out;
  for (std::size_t i = 0; i < count; ++i) {
    double v;
    if (count == 1 || i == 0) {
      v = from;
    } else if (i + 1 == count) {
      v = to;
    } else {
      const double s = static_cast<double>(i) / static_cast<double>(count - 1);
      v = logarithmic ? std::exp(std::log(from) + s * (std::log(to) - std::log(from)))
                      : from + s * (to - from);
    }
    if (spec.kind == ParamKind::Int)
      out.emplace_back(static_cast<std::int64_t>(std::llround(v)));
    else
      out.emplace_back(tidy(v));
  }
  return out;
}

// The parameter names of one [[axis]]: param = "..." or params = ["...", ...].
std::vector<std::string> axis_names(const toml::table& t, const std::string& file,
                                    const std::string& where) {
  const toml::node* param = t.get("param");
  const toml::node* params = t.get("params");
  if ((param != nullptr) == (params != nullptr))
    throw Error(fmt::format("{}: [[axis]] needs param = \"section.key\" or params = "
                            "[\"section.key\", ...] (one of them)",
                            where));
  std::vector<std::string> names;
  if (param) {
    if (!param->is_string())
      throw Error(fmt::format("{}: [[axis]] needs param = \"section.key\"", at(file, *param)));
    names.push_back(resolve_param_name(*param->value<std::string>(),
                                       at(file, *param) + ": [[axis]] param"));
    return names;
  }
  const auto* arr = params->as_array();
  if (!arr || arr->size() < 2)
    throw Error(fmt::format("{}: [[axis]] params must be an array of two or more parameter "
                            "names (one parameter: param = \"...\")",
                            at(file, *params)));
  for (const auto& el : *arr) {
    auto s = el.value<std::string>();
    if (!s)
      throw Error(fmt::format("{}: [[axis]] params must be an array of strings", at(file, *params)));
    std::string name = resolve_param_name(*s, at(file, *params) + ": [[axis]] params");
    if (std::find(names.begin(), names.end(), name) != names.end())
      throw Error(fmt::format("{}: [[axis]] params names {} twice", at(file, *params), name));
    names.push_back(std::move(name));
  }
  return names;
}

// values = [[a1, b1], [a2, b2], ...] of an axis over params = ["a", "b"]: one tuple per point.
std::vector<std::vector<std::pair<ParamValue, std::string>>> tuple_values(
    const toml::node& values, const std::vector<std::string>& names, const std::string& file,
    const std::string& context) {
  const auto* arr = values.as_array();
  if (!arr || arr->empty())
    throw Error(fmt::format("{}: {}: values must be a non-empty array of [{}] tuples",
                            at(file, values), context, names.size()));
  std::vector<std::vector<std::pair<ParamValue, std::string>>> out;
  for (const auto& el : *arr) {
    std::string w = el.source().begin.line ? at(file, el) : at(file, values);
    const auto* tuple = el.as_array();
    if (!tuple || tuple->size() != names.size())
      throw Error(fmt::format("{}: {}: every value must be an array of {} values, one for each "
                              "of params (in that order)",
                              w, context, names.size()));
    std::vector<std::pair<ParamValue, std::string>> row;
    for (std::size_t k = 0; k < names.size(); ++k)
      row.emplace_back(param_value_from_toml(*tuple->get(k), names[k], w), w);
    out.push_back(std::move(row));
  }
  return out;
}

// derive = { param = "system.n", factor = 8.0 } (or an array of such tables): a parameter set to
// factor x the axis's value at each point, e.g. N proportional to W for beds of one depth.
void derive_values(const toml::node& node, Axis& axis, const std::string& file) {
  std::vector<const toml::table*> tables;
  if (const auto* t = node.as_table()) tables.push_back(t);
  else if (const auto* a = node.as_array(); a && a->is_array_of_tables())
    for (const auto& el : *a) tables.push_back(el.as_table());
  if (tables.empty())
    throw Error(fmt::format("{}: axis {}: derive must be {{ param = \"section.key\", factor = .. "
                            "}} or an array of such tables",
                            at(file, node), axis.param));
  const ParamSpec& lead = *find_param(axis.param);
  if (lead.kind != ParamKind::Real && lead.kind != ParamKind::Int)
    throw Error(fmt::format("{}: axis {}: derive needs a numeric axis, {} is {}", at(file, node),
                            axis.param, axis.param, kind_name(lead.kind)));
  for (const toml::table* t : tables) {
    const std::string where = at(file, *t);
    const std::string context = "axis " + axis.param + " derive";
    check_keys(*t, {"param", "factor"}, file, context);
    const toml::node* p = t->get("param");
    if (!p || !p->is_string())
      throw Error(fmt::format("{}: {} needs param = \"section.key\"", where, context));
    LinkedParam linked;
    linked.param = resolve_param_name(*p->value<std::string>(), at(file, *p) + ": " + context);
    const ParamSpec& spec = *find_param(linked.param);
    if (spec.kind != ParamKind::Real && spec.kind != ParamKind::Int)
      throw Error(fmt::format("{}: {}: {} is {}, not a number", where, context, linked.param,
                              kind_name(spec.kind)));
    const double factor = number(*t, "factor", file, context);
    for (const auto& v : axis.values) {
      const double x = factor * (lead.kind == ParamKind::Int
                                     ? static_cast<double>(std::get<std::int64_t>(v))
                                     : std::get<double>(v));
      ParamValue d = spec.kind == ParamKind::Int
                         ? ParamValue(static_cast<std::int64_t>(std::llround(x)))
                         : ParamValue(tidy(x));
      linked.values.push_back(validate_value(spec, std::move(d), where));
    }
    axis.linked.push_back(std::move(linked));
  }
}

// The values of one [[axis]].
Axis parse_axis(const toml::table& t, const std::string& file) {
  Axis axis;
  axis.where = at(file, t);
  check_keys(t, {"param", "params", "values", "linear", "log", "derive"}, file, "[[axis]]");
  const std::vector<std::string> names = axis_names(t, file, axis.where);
  axis.param = names[0];
  const ParamSpec& spec = *find_param(axis.param);
  std::string context = "axis " + axis.param;
  for (std::size_t k = 1; k < names.size(); ++k) context += "+" + names[k];

  int forms = 0;
  for (const char* k : {"values", "linear", "log"}) forms += t.contains(k) ? 1 : 0;
  if (forms != 1)
    throw Error(fmt::format("{}: {}: give exactly one of values = [..], linear = {{..}}, "
                            "log = {{..}}",
                            axis.where, context));
  if (names.size() > 1 && !t.contains("values"))
    throw Error(fmt::format("{}: {}: an axis over several params takes values = [[..], ..]",
                            axis.where, context));
  if (names.size() > 1 && t.contains("derive"))
    throw Error(fmt::format("{}: {}: derive goes with param = \"..\", not with params",
                            axis.where, context));
  std::vector<std::vector<std::pair<ParamValue, std::string>>> raw;  // per point: value, where
  if (const toml::node* values = t.get("values")) {
    if (names.size() > 1) {
      raw = tuple_values(*values, names, file, context);
    } else {
      const auto* arr = values->as_array();
      if (!arr || arr->empty())
        throw Error(fmt::format("{}: {}: values must be a non-empty array", at(file, *values),
                                context));
      for (const auto& el : *arr) {
        std::string w = at(file, el);
        if (el.source().begin.line == 0) w = at(file, *values);
        raw.push_back({{param_value_from_toml(el, axis.param, w), w}});
      }
    }
  } else {
    const bool log = t.contains("log");
    const toml::node& r = *t.get(log ? "log" : "linear");
    for (auto& v : range_values(r, log, spec, file, context + (log ? ".log" : ".linear")))
      raw.push_back({{std::move(v), at(file, r)}});
  }
  for (std::size_t k = 1; k < names.size(); ++k) axis.linked.push_back({names[k], {}});
  std::set<std::string> seen;
  for (auto& row : raw) {
    std::string text;
    for (std::size_t k = 0; k < row.size(); ++k) {
      ParamValue v = validate_value(*find_param(names[k]), row[k].first, row[k].second);
      text += (k ? ", " : "") + format_value(v);
      (k == 0 ? axis.values : axis.linked[k - 1].values).push_back(std::move(v));
    }
    if (!seen.insert(text).second)
      throw Error(fmt::format("{}: {}: value {}{}{} appears twice", row[0].second, context,
                              row.size() > 1 ? "[" : "", text, row.size() > 1 ? "]" : ""));
  }
  if (const toml::node* d = t.get("derive")) derive_values(*d, axis, file);
  return axis;
}

// Parameter sections ([system], [model], ...) of a table, as (name, value, where) settings.
void collect_settings(const toml::table& t, const std::string& file,
                      std::vector<std::tuple<std::string, ParamValue, std::string>>& out) {
  for (const auto& [section, node] : t) {
    std::string s(section.str());
    if (!param_sections().count(s)) continue;
    const auto* sec = node.as_table();
    if (!sec)
      throw Error(fmt::format("{}: '{}' must be a section of key = value lines", at(file, node),
                              s));
    for (const auto& [key, val] : *sec) {
      std::string name = s + "." + std::string(key.str());
      std::string where = at(file, val);
      if (!find_param(name))
        throw Error(fmt::format("{}: unknown parameter '{}' ({})", where, excerpt(name),
                                unknown_param_hint(name)));
      out.emplace_back(name, param_value_from_toml(val, name, where), where);
    }
  }
}

bool valid_step_name(const std::string& s) {
  if (s.empty() || s.size() > 32) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
  });
}

ChainStep parse_step(const toml::table& t, const std::string& file, const ParamSet& base,
                     std::size_t index) {
  ChainStep step;
  step.where = at(file, t);
  std::vector<std::string> allowed = {"name", "from", "when"};
  allowed.insert(allowed.end(), param_sections().begin(), param_sections().end());
  check_keys(t, allowed, file, "[[chain]]");
  std::vector<std::tuple<std::string, ParamValue, std::string>> settings;
  collect_settings(t, file, settings);
  ParamSet probe = base;
  for (auto& [name, value, where] : settings) {
    probe.set(name, value, where);  // validates
    step.settings.emplace_back(name, probe.value(name));
  }
  if (const toml::node* n = t.get("name")) {
    if (!n->is_string())
      throw Error(fmt::format("{}: [[chain]] name must be a string", at(file, *n)));
    step.name = *n->value<std::string>();
  } else {
    step.name = probe.string("run.protocol");
    if (index > 0) step.name += std::to_string(index);
  }
  if (!valid_step_name(step.name))
    throw Error(fmt::format("{}: [[chain]] name '{}' must be 1-32 letters, digits or '_'",
                            step.where, step.name));
  if (const toml::node* n = t.get("from")) {
    if (!n->is_string())
      throw Error(fmt::format("{}: [[chain]] from must be the name of an earlier step",
                              at(file, *n)));
    step.from = *n->value<std::string>();
  }
  if (const toml::node* n = t.get("when")) {
    const auto* arr = n->as_array();
    if (!arr) throw Error(fmt::format("{}: [[chain]] when must be an array of strings", at(file, *n)));
    for (const auto& el : *arr) {
      auto s = el.value<std::string>();
      if (!s) throw Error(fmt::format("{}: [[chain]] when must be an array of strings", at(file, *n)));
      const std::vector<std::string> statuses = run_statuses();  // run/registry.hpp
      if (std::find(statuses.begin(), statuses.end(), *s) == statuses.end())
        throw Error(fmt::format("{}: [[chain]] when: '{}' is not a run status (one of: {})",
                                at(file, *n), *s, fmt::join(statuses, ", ")));
      step.when.push_back(*s);
    }
    if (step.from.empty())
      throw Error(fmt::format("{}: [[chain]] when needs from = \"<earlier step>\"", at(file, *n)));
  }
  return step;
}

std::string read_file(const std::filesystem::path& path, const std::string& what) {
  return read_input_file(path, what);
}

}  // namespace

std::vector<std::string> Axis::params() const {
  std::vector<std::string> names = {param};
  for (const auto& l : linked) names.push_back(l.param);
  return names;
}

std::vector<std::pair<std::string, ParamValue>> Axis::assignments(std::size_t i) const {
  std::vector<std::pair<std::string, ParamValue>> out = {{param, values.at(i)}};
  for (const auto& l : linked) out.emplace_back(l.param, l.values.at(i));
  return out;
}

const char* seed_mode_name(SeedMode mode) {
  switch (mode) {
    case SeedMode::PerPoint: return "per_point";
    case SeedMode::Shared: return "shared";
    case SeedMode::Fixed: return "fixed";
  }
  return "?";
}

std::string resolve_param_name(std::string_view name, const std::string& where) {
  if (find_param(name)) return std::string(name);
  if (name.find('.') == std::string_view::npos) {
    const ParamSpec* match = nullptr;
    int count = 0;
    for (const auto& p : parameter_table())
      if (p.key == name) match = &p, ++count;
    if (count == 1) return match->name();
    if (count > 1)
      throw Error(fmt::format("{}: '{}' is ambiguous: write section.key", where, name));
  }
  throw Error(fmt::format("{}: unknown parameter '{}' ({})", where, excerpt(name),
                          unknown_param_hint(name)));
}

Plan load_plan(const std::filesystem::path& path) {
  return parse_plan(read_file(path, "plan"), path);
}

namespace {

// The base configuration: an optional `base` file, then the plan's own sections.
void parse_base(const toml::table& doc, const std::string& file,
                const std::filesystem::path& source, Plan& plan) {
  if (const toml::node* b = doc.get("base")) {
    if (!b->is_string())
      throw Error(fmt::format("{}: base must be the path of a configuration file", at(file, *b)));
    std::filesystem::path p = *b->value<std::string>();
    if (p.is_relative()) p = source.parent_path() / p;
    try {
      plan.base = ParamSet::from_toml_file(p);
    } catch (const Error& e) {
      throw Error(fmt::format("{}: base: {}", at(file, *b), e.what()));
    }
  }
  {
    std::vector<std::tuple<std::string, ParamValue, std::string>> settings;
    collect_settings(doc, file, settings);
    for (auto& [name, value, where] : settings) plan.base.set(name, value, where);
  }
}

// [sweep]: name, replicas, seed and how replicas get their seeds.
void parse_sweep_section(const toml::table& doc, const std::string& file, Plan& plan) {
  plan.seed = static_cast<std::uint64_t>(plan.base.integer("system.seed"));
  if (const toml::node* s = doc.get("sweep")) {
    const auto* t = s->as_table();
    if (!t) throw Error(fmt::format("{}: sweep must be a section [sweep]", at(file, *s)));
    check_keys(*t, {"name", "replicas", "seed", "seeds"}, file, "[sweep]");
    if (const toml::node* n = t->get("name")) {
      if (!n->is_string()) throw Error(fmt::format("{}: [sweep] name must be a string", at(file, *n)));
      plan.name = *n->value<std::string>();
    }
    if (const toml::node* n = t->get("replicas")) {
      auto v = n->value_exact<std::int64_t>();
      if (!v || *v < 1 || *v > 1000000)
        throw Error(fmt::format("{}: [sweep] replicas must be a whole number in [1, 1000000]",
                                at(file, *n)));
      plan.replicas = static_cast<int>(*v);
    }
    if (const toml::node* n = t->get("seed")) {
      auto v = n->value_exact<std::int64_t>();
      if (!v || *v < 0)
        throw Error(fmt::format("{}: [sweep] seed must be a whole number >= 0", at(file, *n)));
      plan.seed = static_cast<std::uint64_t>(*v);
    }
    if (const toml::node* n = t->get("seeds")) {
      auto v = n->value<std::string>();
      if (v && *v == "per_point") plan.seed_mode = SeedMode::PerPoint;
      else if (v && *v == "shared") plan.seed_mode = SeedMode::Shared;
      else if (v && *v == "fixed") plan.seed_mode = SeedMode::Fixed;
      else
        throw Error(fmt::format("{}: [sweep] seeds must be one of: per_point, shared, fixed",
                                at(file, *n)));
      if (plan.seed_mode == SeedMode::Fixed && plan.replicas > 1)
        throw Error(fmt::format("{}: [sweep] seeds = \"fixed\" gives every replica the same "
                                "seed: use replicas = 1",
                                at(file, *n)));
    }
  }
}

// [[axis]] tables: no parameter on two axes; no seed axis with replicas.
void parse_axes(const toml::table& doc, const std::string& file, Plan& plan) {
  if (const toml::node* a = doc.get("axis")) {
    const auto* arr = a->as_array();
    if (!arr || !arr->is_array_of_tables())
      throw Error(fmt::format("{}: axes are written as [[axis]] tables", at(file, *a)));
    std::set<std::string> names;
    for (const auto& el : *arr) {
      Axis axis = parse_axis(*el.as_table(), file);
      for (const auto& name : axis.params())
        if (!names.insert(name).second)
          throw Error(fmt::format("{}: a second axis over {}", axis.where, name));
      plan.axes.push_back(std::move(axis));
    }
  }
  for (const auto& axis : plan.axes) {
    const auto names = axis.params();
    if (std::find(names.begin(), names.end(), "system.seed") != names.end() && plan.replicas > 1)
      throw Error(fmt::format("{}: an axis over system.seed needs replicas = 1 (replicas derive "
                              "their own seeds)",
                              axis.where));
  }
}

// A step's `when` names statuses its `from` step's protocol can end with (model/protocol_table.hpp,
// each row's statuses): `when = ["completed"]` after a protocol A step would skip every run of
// the step, since A never ends that way. Not checked where run.protocol is an axis.
void check_when_statuses(const Plan& plan, const ChainStep& step) {
  if (step.when.empty()) return;
  for (const auto& axis : plan.axes)
    for (const auto& axis_param : axis.params())
      if (axis_param == "run.protocol") return;
  const auto from = std::find_if(plan.chain.begin(), plan.chain.end(),
                                 [&](const ChainStep& c) { return c.name == step.from; });
  if (from == plan.chain.end()) return;
  std::string protocol = plan.base.string("run.protocol");
  for (const auto& [name, value] : from->settings)
    if (name == "run.protocol") protocol = std::get<std::string>(value);
  const ProtocolEntry* entry = find_protocol(protocol);
  if (!entry) return;
  const std::vector<std::string> statuses = statuses_of(*entry);
  for (const auto& w : step.when)
    if (std::find(statuses.begin(), statuses.end(), w) == statuses.end())
      throw Error(fmt::format("{}: [[chain]] '{}': when: '{}' is not a status of protocol {}, "
                              "which step '{}' runs (it ends as one of: {}); no run of '{}' "
                              "would start",
                              step.where, step.name, w, protocol, step.from,
                              fmt::join(statuses, ", "), step.name));
}

// [[chain]] steps (one step of the base protocol without any): unique names, `from` an earlier
// step, no step setting an axis' parameter or the seed.
void parse_chain(const toml::table& doc, const std::string& file, Plan& plan) {
  if (const toml::node* c = doc.get("chain")) {
    const auto* arr = c->as_array();
    if (!arr || !arr->is_array_of_tables())
      throw Error(fmt::format("{}: chain steps are written as [[chain]] tables", at(file, *c)));
    for (const auto& el : *arr)
      plan.chain.push_back(parse_step(*el.as_table(), file, plan.base, plan.chain.size()));
  }
  if (plan.chain.empty()) {
    ChainStep step;
    step.name = plan.base.string("run.protocol");
    step.where = file;
    plan.chain.push_back(step);
  }
  std::set<std::string> step_names;
  for (const auto& step : plan.chain) {
    if (!step.from.empty() && !step_names.count(step.from))
      throw Error(fmt::format("{}: [[chain]] '{}': from = '{}' is not an earlier step", step.where,
                              step.name, step.from));
    if (!step_names.insert(step.name).second)
      throw Error(fmt::format("{}: a second [[chain]] step named '{}'", step.where, step.name));
    for (const auto& [name, value] : step.settings) {
      for (const auto& axis : plan.axes)
        for (const auto& axis_param : axis.params())
          if (axis_param == name)
              throw Error(fmt::format("{}: [[chain]] '{}' sets {}, which is also an axis ({})",
                                    step.where, step.name, name, axis.where));
      if (name == "run.start_from" && !step.from.empty())
        throw Error(fmt::format("{}: [[chain]] '{}' has both from and run.start_from",
                                step.where, step.name));
      if (name == "system.seed")
        throw Error(fmt::format("{}: [[chain]] '{}' sets system.seed: seeds come from [sweep]",
                                step.where, step.name));
    }
    check_when_statuses(plan, step);
    if (!step.from.empty())
      for (const auto& axis : plan.axes)
        for (const auto& axis_param : axis.params())
          if (axis_param == "run.start_from")
            throw Error(fmt::format("{}: [[chain]] '{}' has from, and run.start_from is an axis",
                                    step.where, step.name));
  }
}

}  // namespace

Plan parse_plan(std::string_view text, const std::filesystem::path& source) {
  Plan plan;
  plan.source = source;
  plan.text = std::string(text);
  const std::string file = source.string();
  const toml::table doc = parse_toml_document(text, file);
  check_keys(doc, top_level_keys(), file, "the plan");
  parse_base(doc, file, source, plan);
  parse_sweep_section(doc, file, plan);
  parse_axes(doc, file, plan);
  parse_chain(doc, file, plan);
  return plan;
}

}  // namespace shields::sweep
