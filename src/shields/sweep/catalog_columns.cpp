// The columns of the catalog's `runs` table: identity, parameters, state and results, bookkeeping.
#include <set>
#include <string>
#include <vector>

#include "shields/model/params.hpp"
#include "shields/model/result_schema.hpp"
#include "shields/sweep/catalog.hpp"

namespace shields::sweep {

namespace {

bool is_param_section(const std::string& s) {
  return s == "system" || s == "model" || s == "fluid" || s == "turbulence" || s == "run";
}

// The catalog column of a result field (result_schema.hpp).
Column result_column(const ResultField& f) {
  std::string doc = f.meaning + " (summary.json `" + f.path + "`";
  if (f.unit != "-" && f.unit != "1") doc += ", " + f.unit;
  if (f.protocols != "all") doc += "; protocol " + f.protocols;
  doc += ")";
  return {f.column, f.type, doc, "", f.path};
}

std::vector<Column> build_columns() {
  std::vector<Column> c = {
      {"id", "TEXT", "run id: p<12 hex digits of the point hash>-r<replica>-<step>; also the "
                     "directory name under runs/", ""},
      {"plan_index", "INTEGER", "position in the expanded plan (points x replicas x steps)", ""},
      {"point", "INTEGER", "ordinal of the point (cartesian product of the axes, first axis "
                           "slowest); may change when points are added", ""},
      {"point_hash", "TEXT", "64-bit FNV-1a hash of the point's axis assignments (hex)", ""},
      {"replica", "INTEGER", "replica index, 0-based", ""},
      {"step", "TEXT", "chain step name", ""},
      {"step_index", "INTEGER", "position of the step in the chain", ""},
      {"upstream", "TEXT", "id of the run whose final state this run starts from (NULL: none)", ""},
      {"upstream_when", "TEXT", "required protocol status of the upstream run, '|'-separated "
                                "(NULL: any)", ""},
      {"axes", "TEXT", "the point's axis values, a JSON object keyed by parameter name", ""},
  };
  // State, then the result columns of the schema (status first), then bookkeeping with the
  // schema's timing columns.
  std::vector<Column> tail = {{"state", "TEXT", "pending | running | done | failed | skipped", ""},
                              result_column(*result_field("status"))};
  tail.push_back({"error", "TEXT", "why a run failed or was skipped (the end of its stderr.log)", ""});
  tail.push_back({"exit_code", "INTEGER",
                  "exit status of the last `shields run` (0 finished, 2 bad input, 3 interrupted, "
                  "4 numerical failure; 128+N killed by signal N)",
                  ""});
  for (const auto& f : result_schema())
    if (!f.column.empty() && f.deterministic && f.path != "status") tail.push_back(result_column(f));
  tail.push_back({"output", "TEXT", "the run directory, relative to DIR", ""});
  for (const auto& f : result_schema())
    if (!f.column.empty() && !f.deterministic) tail.push_back(result_column(f));
  const std::vector<Column> bookkeeping = {
      {"elapsed_seconds", "REAL", "wall seconds the sweep spent on the run, all attempts", ""},
      {"cpu_seconds", "REAL", "CPU seconds (user + system) of the run's `shields run` processes, "
                              "all attempts: its actual cost in core-seconds", ""},
      {"attempts", "INTEGER", "times the run was handed to a worker", ""},
      {"resumes", "INTEGER", "times it was resumed from a checkpoint", ""},
      {"started_at", "TEXT", "UTC start of the last attempt (ISO 8601)", ""},
      {"finished_at", "TEXT", "UTC end (ISO 8601)", ""},
      {"host", "TEXT", "host name of the worker that ran it", ""},
      {"worker", "TEXT", "worker: local.<slot> or rank<r>.<slot>", ""},
      {"version", "TEXT", "shields version that ran it", ""},
      {"config", "TEXT", "the resolved configuration (TOML, every parameter)", ""},
      {"summary", "TEXT", "the run's summary.json", ""},
  };
  tail.insert(tail.end(), bookkeeping.begin(), bookkeeping.end());
  // Parameter columns take the bare key unless it is taken by a fixed column.
  std::set<std::string> names;
  for (const auto& col : c) names.insert(col.name);
  for (const auto& col : tail) names.insert(col.name);
  for (const auto& p : parameter_table()) {
    if (!is_param_section(p.section)) continue;
    std::string name = p.key;
    if (names.count(name)) name = p.section + "_" + p.key;
    names.insert(name);
    std::string type = "TEXT";
    if (p.kind == ParamKind::Int || p.kind == ParamKind::Bool) type = "INTEGER";
    if (p.kind == ParamKind::Real) type = "REAL";
    std::string doc = "parameter " + p.name() + ": " + p.doc;
    if (p.name() == "system.seed") doc = "parameter system.seed: the run's derived seed";
    if (p.name() == "run.start_from")
      doc = "parameter run.start_from as planned (a chained run's start is `upstream`)";
    c.push_back({name, type, doc, p.name()});
  }
  c.insert(c.end(), tail.begin(), tail.end());
  return c;
}

}  // namespace

const std::vector<Column>& column_table() {
  static const std::vector<Column> table = build_columns();
  return table;
}

}  // namespace shields::sweep
