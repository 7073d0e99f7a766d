// `shields schema [--markdown summary|catalog|timeseries]`: the result schema
// (model/result_schema.hpp), the catalog's columns and the time series' columns
// (model/observables.hpp), as the tables of docs/formats.md (summary, timeseries) and
// docs/sweep.md (catalog).
#include <cstdio>
#include <memory>

#include <fmt/format.h>

#include "shields/cli/commands.hpp"
#include "shields/model/result_schema.hpp"
#include "shields/sweep/catalog.hpp"

namespace shields::cli {

namespace {

// A table cell: '|' escaped.
std::string cell(const std::string& text) {
  std::string out;
  for (char c : text) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

std::string summary_markdown() {
  std::string out =
      "| field | type | unit | protocols | catalog column | meaning |\n|---|---|---|---|---|---|\n";
  for (const auto& f : result_schema())
    out += fmt::format("| `{}` | {} | {} | {} | {} | {}{} |\n", f.path, f.type, f.unit, f.protocols,
                       f.column.empty() ? "–" : "`" + f.column + "`", cell(f.meaning),
                       f.deterministic ? "" : " (timing: not deterministic)");
  return out;
}

// The columns timeseries.csv can hold (model/observables.hpp), for docs/formats.md.
std::string timeseries_markdown() {
  std::string out = "| column | unit | written | meaning |\n|---|---|---|---|\n";
  for (const SeriesColumn& c : series_columns()) {
    const std::string when = c.name == "t"                ? "always, first"
                             : c.when == "all"            ? "by default"
                             : c.when == "frictional"     ? "by default in frictional runs (`model.friction` > 0)"
                             : c.when == "coupled"        ? "by default in coupled-fluid runs (`model.fluid_profile = \"mixing_length\"`)"
                                                          : "when named";
    out += fmt::format("| `{}` | {} | {} | {} |\n", c.name, c.unit, when, cell(c.meaning));
  }
  return out;
}

// The columns of `runs` that are not parameters: those before the parameters (identity), and
// those after them (state, results, bookkeeping).
std::string catalog_markdown() {
  std::string identity, rest;
  bool after_params = false;
  for (const auto& c : sweep::column_table()) {
    if (!c.param.empty()) {
      after_params = true;
      continue;
    }
    (after_params ? rest : identity) +=
        fmt::format("| `{}` | {} | {} |\n", c.name, c.type, cell(c.doc));
  }
  const std::string head = "| column | type | meaning |\n|---|---|---|\n";
  return "Identity:\n\n" + head + identity + "\nState, results and bookkeeping:\n\n" + head + rest;
}

std::string plain() {
  std::string out;
  for (const auto& f : result_schema())
    out += fmt::format("  {:<38} {:<8} {:<10} {:<6} {}\n", f.path, f.type, f.unit, f.protocols,
                       f.meaning);
  return out;
}

}  // namespace

std::string schema_markdown(const std::string& which) {
  if (which == "timeseries") return timeseries_markdown();
  return which == "summary" ? summary_markdown() : catalog_markdown();
}

void add_schema_command(CLI::App& app) {
  auto which = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "schema", "list the fields of summary.json (the result schema) and the catalog's columns");
  cmd->add_option("--markdown", *which,
                  "print a table of the docs: summary or timeseries (docs/formats.md), or catalog "
                  "(docs/sweep.md)")
      ->check(CLI::IsMember({"summary", "catalog", "timeseries"}));
  cmd->callback([which] {
    const std::string text = which->empty() ? plain() : schema_markdown(*which);
    std::fputs(text.c_str(), stdout);
  });
}

}  // namespace shields::cli
