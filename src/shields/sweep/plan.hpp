#pragma once
// Sweep plans: a base configuration, axes over parameters, replicas and a chain of protocol steps
// per point, expanded into a flat, ordered list of runs. The format is documented in docs/sweep.md.
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "shields/model/params.hpp"

namespace shields::sweep {

// How the seed of each run is derived from the plan's base seed.
enum class SeedMode {
  PerPoint,  // from (base seed, point, replica): every run has its own initial configuration
  Shared,    // from (base seed, replica): the points of one replica share an initial configuration
  Fixed,     // the base seed itself (only with replicas = 1)
};

// A parameter set together with an axis's leading parameter: values[i] goes with the axis's
// values[i] (from `params = [..]` with tuple values, or from `derive = ..`).
struct LinkedParam {
  std::string param;                // full name, "section.key"
  std::vector<ParamValue> values;   // one per value of the axis, validated
};

struct Axis {
  std::string param;                // full name, "section.key" (the first of `params`)
  std::vector<ParamValue> values;   // validated against the parameter table
  std::vector<LinkedParam> linked;  // parameters that vary together with `param` (often none)
  std::string where;                // "plan.toml:12"

  // Every parameter this axis sets: param, then the linked ones.
  std::vector<std::string> params() const;
  // The assignments of value i: (param, values[i]), then each linked parameter's.
  std::vector<std::pair<std::string, ParamValue>> assignments(std::size_t i) const;
};

// One step of the chain that every point runs, e.g. protocol A, then protocol B from A's end state.
struct ChainStep {
  std::string name;                 // unique, [A-Za-z0-9_]+; part of the run ids
  std::string from;                 // an earlier step whose final state this one starts from
  std::vector<std::string> when;    // run only if `from`'s protocol status is one of these
  std::vector<std::pair<std::string, ParamValue>> settings;  // applied after the axes
  std::string where;
};

struct Plan {
  std::filesystem::path source;     // the plan file
  std::string text;                 // its contents, stored in the catalog
  std::string name;                 // [sweep] name (informational)
  ParamSet base;                    // base file + the plan's inline sections
  std::vector<Axis> axes;           // in file order; the first varies slowest
  std::vector<ChainStep> chain;     // at least one step
  int replicas = 1;
  std::uint64_t seed = 1;
  SeedMode seed_mode = SeedMode::PerPoint;
};

// One run of the expanded plan.
struct PlannedRun {
  std::string id;                   // stable: "p<12 hex of the point hash>-r<replica>-<step>"
  std::size_t index = 0;            // position in the expanded plan
  std::size_t point = 0;            // ordinal of the point (changes when points are added)
  std::uint64_t point_hash = 0;     // identity of the point: a hash of its axis values
  int replica = 0;
  std::size_t step_index = 0;
  std::string step;
  std::string upstream;             // id of the run whose final state this one starts from
  std::vector<std::string> when;    // required protocol status of the upstream run (empty: any)
  std::vector<std::pair<std::string, ParamValue>> point_values;  // the axis assignments
  std::uint64_t seed = 0;
  ParamSet config;                  // the resolved configuration (start_from as planned)
};

// Bounds on what a plan may ask for (memory: every planned run holds its configuration).
inline constexpr std::size_t max_plan_runs = 100'000;
inline constexpr double max_axis_count = 1e6;

// Parse and validate a plan. Every error is a shields::Error naming the file, line and key.
Plan load_plan(const std::filesystem::path& path);
Plan parse_plan(std::string_view text, const std::filesystem::path& source);

// Expand into runs: points (cartesian product of the axes) x replicas x chain steps, in that
// nesting order. Every run's configuration is validated here.
std::vector<PlannedRun> expand_plan(const Plan& plan);

// Where "permanent" in protocol B and "never stopped" in protocol A are not decided over the same
// time (docs/protocols.md, "Permanence"): the horizons run.t_max of the protocol-A runs at Θ > 0
// (settling runs at Θ = 0 decide nothing) and of the protocol-B runs differ, or B runs use the
// early verdict run.t_hold_max. One line per finding, empty when they agree; `runs` may gather
// several plans (shields reproduce).
std::vector<std::string> horizon_notes(const std::vector<PlannedRun>& runs);

// The canonical text of a point's assignments, the input of its hash.
std::string point_key(const std::vector<std::pair<std::string, ParamValue>>& values);

// `shields plan` output: a table of the expanded runs, or JSON lines.
std::string format_plan_table(const Plan& plan, const std::vector<PlannedRun>& runs);
std::string format_plan_json(const Plan& plan, const std::vector<PlannedRun>& runs);

// Aligned columns, two spaces apart: left-aligned, or (right_align) the first column left and the
// others right.
std::string format_text_table(const std::vector<std::string>& header,
                              const std::vector<std::vector<std::string>>& rows, bool right_align);

// Full parameter name for a plan key: "section.key", or a bare key that names exactly one
// parameter ("theta" -> "model.theta"). Throws shields::Error naming `where` otherwise.
std::string resolve_param_name(std::string_view name, const std::string& where);

const char* seed_mode_name(SeedMode mode);

}  // namespace shields::sweep
