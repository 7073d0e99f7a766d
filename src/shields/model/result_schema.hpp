#pragma once
// The result schema: every field of summary.json, declared once. It generates the keys of
// summary.json (run/run_summary.cpp: a field set that is not declared is an error, a
// declared one that is not set is null), the result columns of the sweep catalog
// (sweep/catalog_columns.cpp), the names the analysis reads them by (analysis/sweep_io.cpp), and
// the tables of docs/formats.md and docs/sweep.md (`shields schema --markdown`).
#include <string>
#include <vector>

#include "shields/model/observables.hpp"
#include "shields/model/protocol_table.hpp"
#include "shields/model/result_field.hpp"

namespace shields {

// "fixed completed; A stopped, mobile; ...", from the protocol registry.
inline std::string protocol_statuses() {
  std::string out;
  for (const auto& e : protocol_registry)
    out += std::string(out.empty() ? "" : "; ") + e.name + " " + e.statuses;
  return out;
}

// The results.final.* rows: the step observables summary.json keeps (model/observables.hpp).
inline std::vector<ResultField> final_observable_fields() {
  std::vector<ResultField> out;
  for (const Observable& o : step_observables)
    if (o.catalog)
      out.push_back({std::string("results.final.") + o.name, o.type, o.unit, "all", o.catalog,
                     std::string(o.meaning) + " at the end"});
  return out;
}

inline const std::vector<ResultField>& result_schema() {
  static const std::vector<ResultField> fields = [] {
    std::vector<ResultField> f = {
      {"shields_version", "TEXT", "-", "all", "", "version of shields that ran it"},
      {"protocol", "TEXT", "-", "all", "", "run.protocol: " + protocol_name_list()},
      {"status", "TEXT", "-", "all", "status", "how the run ended: " + protocol_statuses()},
      {"steps", "INTEGER", "1", "all", "steps", "time steps taken"},
      {"simulated_time", "REAL", "tau_s", "all", "simulated_time", "simulated time at the end"},
      {"dt", "REAL", "tau_s", "all", "", "time step"},
      {"n", "INTEGER", "1", "all", "", "number of grains"},
      {"width", "REAL", "D_s", "all", "", "horizontal period W"},
      {"theta", "REAL", "1", "all", "", "Shields number Θ at the end (B: the last Θ of the ramp)"},
      {"gamma", "REAL", "1", "all", "", "drag rate Γ"},
      {"b", "REAL", "1", "all", "", "fluid-profile steepness b"},
      {"reynolds", "REAL", "1", "all", "reynolds", "particle Reynolds number Re_p = rep_factor Θ / Γ²"},
      {"lens", "TEXT", "-", "all", "",
       "lens areas of φ: table (the fast tables) or exact (the closed form: model.lens = exact)"},
    };
    // Each protocol's own results, from its row (model/protocol_table.hpp), in the table's order.
    for (const auto& e : protocol_registry)
      if (e.results) {
        const std::size_t first = f.size();
        e.results(f);
        for (std::size_t k = first; k < f.size(); ++k) f[k].protocols = e.name;
      }
    for (ResultField& r : final_observable_fields()) f.push_back(std::move(r));
    const std::vector<ResultField> rest = {
      {"results.final.surface_height", "REAL", "D_s", "all", "final_surface_height",
       "bed surface height y_surf at the end"},
      {"performance.wall_seconds", "REAL", "s", "all", "wall_seconds",
       "wall time of the run, all its segments", false},
      {"performance.particle_steps_per_second", "REAL", "1/s", "all", "particle_steps_per_second",
       "grains × steps per wall second of the last segment", false},
      {"performance.neighbor_list_builds", "INTEGER", "1", "all", "",
       "neighbour-list builds of the last segment", false},
      {"logged", "JSON", "-", "all", "",
       "the last values of what the run logs beyond its default columns: the columns "
       "output.timeseries_columns names itself and the quantities of one's own (the Python "
       "module's `log`), {name: value}; only in runs that log them", true, true},
      {"operations", "JSON", "-", "all", "",
       "what changed the run beyond its configuration (the Python module's updaters and "
       "custom force): updaters (their step intervals), state_changes (how many changes they "
       "made), custom_force (array, or callable and its refresh interval); only in runs "
       "changed so",
       true, true},
    };
    f.insert(f.end(), rest.begin(), rest.end());
    return f;
  }();
  return fields;
}

// The field at `path`, or nullptr.
inline const ResultField* result_field(const std::string& path) {
  for (const auto& f : result_schema())
    if (f.path == path) return &f;
  return nullptr;
}

}  // namespace shields
