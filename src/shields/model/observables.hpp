#pragma once
// The step observables, declared once: what the engine measures after every step
// (StepObservables, filled by engine/simulation.cpp) and one row per observable, which the time
// series (the columns of timeseries.csv, run/run_outputs.cpp), summary.json's
// results.final.* (model/result_schema.hpp, run/run_summary.cpp, the catalog columns),
// the Python module's Simulation.observables and docs/formats.md read.
#include <array>
#include <cstdint>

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
