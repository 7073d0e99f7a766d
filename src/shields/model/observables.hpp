#pragma once
// The step observables, declared once: what the engine measures after every step
// (StepObservables, filled by engine/simulation.cpp) and one row per observable, which the time
// series (the columns of timeseries.csv, run/run_outputs.cpp), summary.json's
// results.final.* (model/result_schema.hpp, run/run_summary.cpp, the catalog columns),
// the Python module's Simulation.observables and docs/formats.md read.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace shields {

struct StepObservables {
  double a_max = 0;        // max_i |a_i| (x dropped for wall grains), g'
  double mean_vx = 0;      // mean horizontal grain velocity, V_s
  double max_speed = 0;    // max_i |v_i|, V_s
  double kinetic_energy = 0;     // translational
  double rotational_energy = 0;  // Σ ½ I_i ω_i² (zero without friction)
  std::int64_t contacts = 0;  // grain-grain + grain-wall contacts
};

struct Observable {
  const char* name;     // timeseries.csv column, results.final.<name>, Simulation.observables key
  const char* type;     // REAL or INTEGER
  const char* unit;
  // Its catalog column as results.final.<name> ("": in summary.json only; nullptr: not in
  // summary.json).
  const char* catalog;
  const char* meaning;
  bool frictional_only;  // only frictional runs have it (after surface_height in the time series)
  double (*real)(const StepObservables&);          // a REAL's value, else nullptr
  std::int64_t (*count)(const StepObservables&);   // an INTEGER's value, else nullptr
};

inline constexpr std::array<Observable, 6> step_observables{{
    {"mean_vx", "REAL", "V_s", "final_mean_vx", "mean horizontal grain velocity v̄_g", false,
     [](const StepObservables& o) { return o.mean_vx; }, nullptr},
    {"a_max", "REAL", "g'", "final_a_max", "largest |a_i|", false,
     [](const StepObservables& o) { return o.a_max; }, nullptr},
    {"max_speed", "REAL", "V_s", "", "largest |v_i|", false,
     [](const StepObservables& o) { return o.max_speed; }, nullptr},
    {"kinetic_energy", "REAL", "m_s V_s^2", "final_kinetic_energy", "kinetic energy", false,
     [](const StepObservables& o) { return o.kinetic_energy; }, nullptr},
    {"contacts", "INTEGER", "1", "final_contacts", "grain-grain and grain-wall contacts", false,
     nullptr, [](const StepObservables& o) { return o.contacts; }},
    {"rotational_energy", "REAL", "m_s V_s^2", nullptr, "rotational kinetic energy Σ ½ I_i ω_i²",
     true, [](const StepObservables& o) { return o.rotational_energy; }, nullptr},
}};

}  // namespace shields

namespace shields {

// The columns timeseries.csv can hold, declared once (docs/formats.md's table is generated from
// it: `shields schema --markdown timeseries`). A run writes the default ones (`when` "all", and
// "frictional"/"coupled" in those runs), in table order, unless output.timeseries_columns names
// its own (run/run_outputs.cpp computes them; t always comes first).
enum class SeriesSource {
  time, theta, observable, surface_height, transport_rate, transport_rate_star, step,
  potential_energy, total_energy
};
struct SeriesColumn {
  std::string name, unit, meaning;
  // Default in: "all" runs, "frictional" (model.friction > 0) or "coupled"
  // (model.fluid_profile = "mixing_length") runs; "" only when output.timeseries_columns names it.
  std::string when;
  SeriesSource source;
  const Observable* observable = nullptr;  // SeriesSource::observable
};

inline const std::vector<SeriesColumn>& series_columns() {
  static const std::vector<SeriesColumn> table = [] {
    std::vector<SeriesColumn> t = {
        {"t", "tau_s", "simulated time (always the first column)", "all", SeriesSource::time},
        {"theta", "1", "Shields number Θ at that time", "all", SeriesSource::theta}};
    auto observables = [&](bool frictional) {
      for (const Observable& o : step_observables)
        if (o.frictional_only == frictional)
          t.push_back({o.name, o.unit, o.meaning, frictional ? "frictional" : "all",
                       SeriesSource::observable, &o});
    };
    observables(false);
    t.push_back({"surface_height", "D_s", "bed surface height y_surf, docs/model.md §5", "all",
                 SeriesSource::surface_height});
    observables(true);
    t.push_back({"q", "m_s V_s / D_s", "transport rate Σ m_i v_x,i / W", "coupled",
                 SeriesSource::transport_rate});
    t.push_back({"q_star", "1",
                 "q* = q / (ρ_g sqrt((s − 1) g D³)), ρ_g = 4/π, s = fluid.density_ratio",
                 "coupled", SeriesSource::transport_rate_star});
    t.push_back({"step", "1", "time steps taken", "", SeriesSource::step});
    t.push_back({"potential_energy", "m_s g' D_s",
                 "contact, wall and gravitational energy (an energy pass over the contacts)", "",
                 SeriesSource::potential_energy});
    t.push_back({"total_energy", "m_s g' D_s",
                 "kinetic + rotational + potential energy", "", SeriesSource::total_energy});
    return t;
  }();
  return table;
}

// The columns of a run: the defaults of its kind of run for an empty `spec`, else t and the
// names `spec` lists (separated by commas or spaces; "default" stands for the default columns),
// each once (model/observables.cpp); an unknown or repeated name is an OptionError naming it
// and the choices.
std::vector<const SeriesColumn*> resolve_series_columns(const std::string& spec, bool frictional,
                                                        bool coupled);
// The columns `spec` names itself (not through "default", and not t), in its order: the ones a
// run logs beyond its defaults (summary.json's `logged`, the batch log line). `spec` is one
// resolve_series_columns accepts.
std::vector<const SeriesColumn*> named_series_columns(const std::string& spec);

}  // namespace shields
