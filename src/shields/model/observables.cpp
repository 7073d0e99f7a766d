// The columns of a run's timeseries.csv from output.timeseries_columns (model/observables.hpp).
#include "shields/model/observables.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "shields/base/error.hpp"
#include "shields/model/spelling.hpp"

namespace shields {

namespace {

std::vector<std::string> split_names(const std::string& spec) {
  std::vector<std::string> names;
  std::string name;
  for (const char c : spec + ",") {
    if (c == ',' || c == ' ' || c == '\t') {
      if (!name.empty()) names.push_back(name);
      name.clear();
    } else {
      name += c;
    }
  }
  return names;
}

}  // namespace

std::vector<const SeriesColumn*> resolve_series_columns(const std::string& spec, bool frictional,
                                                        bool coupled) {
  const auto& table = series_columns();
  std::vector<const SeriesColumn*> defaults;
  for (const SeriesColumn& c : table)
    if (c.when == "all" || (c.when == "frictional" && frictional) ||
        (c.when == "coupled" && coupled))
      defaults.push_back(&c);
  const std::vector<std::string> names = split_names(spec);
  if (names.empty()) return defaults;
  std::vector<std::string> choices{"default"};
  for (const SeriesColumn& c : table) choices.push_back(c.name);
  std::vector<const SeriesColumn*> out{&table.front()};  // t, always first
  auto add = [&](const SeriesColumn* c) {
    if (std::find(out.begin(), out.end(), c) != out.end() && c != &table.front())
      throw Error(fmt::format("output.timeseries_columns = '{}': column '{}' is named twice (or is "
                              "among the default columns named by 'default')",
                              spec, c->name));
    if (c != &table.front()) out.push_back(c);
  };
  for (const std::string& name : names) {
    if (name == "default") {
      for (const SeriesColumn* c : defaults) add(c);
      continue;
    }
    const auto it = std::find_if(table.begin(), table.end(),
                                 [&](const SeriesColumn& c) { return c.name == name; });
    if (it == table.end()) {
      std::string list;
      for (const std::string& c : choices) list += (list.empty() ? "" : ", ") + c;
      throw Error(fmt::format("output.timeseries_columns = '{}': unknown column '{}' (did you mean "
                              "'{}'?); the columns are: {} (docs/formats.md, timeseries.csv)",
                              spec, name, closest_name(name, choices), list));
    }
    add(&*it);
  }
  return out;
}

std::vector<const SeriesColumn*> named_series_columns(const std::string& spec) {
  const auto& table = series_columns();
  std::vector<const SeriesColumn*> out;
  for (const std::string& name : split_names(spec))
    for (const SeriesColumn& c : table)
      if (c.name == name && &c != &table.front()) out.push_back(&c);
  return out;
}

}  // namespace shields
