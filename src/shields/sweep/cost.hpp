#pragma once
// Cost of a sweep plan before it runs: particle-steps of every run from its N, its time step and
// the simulated time its protocol can take, and core-seconds from a measured throughput of this
// build on static and on mobile beds. An estimate, documented in docs/sweep.md ("Costs").
#include <string>
#include <vector>

#include "shields/model/params.hpp"
#include "shields/sweep/plan.hpp"

namespace shields::sweep {

// Particle-steps per core-second (one thread) of this build.
struct Throughput {
  double static_rate = 0;  // a bed at rest (protocol B's ramp)
  double mobile_rate = 0;  // a bed in motion (protocol A, B's holds, fixed runs)
  std::string source;      // where the numbers come from, printed with every estimate
  // With model.phi_tolerance > 0 (docs/model.md §4) each rate is multiplied by its factor: the
  // recorded ratio of whole runs with ε = 1e-3 to the exact model's (docs/sweep.md, Costs).
  double tolerant_static_factor = 2.29;
  double tolerant_mobile_factor = 0.89;
};

// The simulated time one run can take and what it costs. For protocol A: t_max (an upper bound;
// a bed that stops ends earlier). For protocol B: the ramp from theta_start (or the run's Θ) to
// theta_max, one check window per level (at least a block of model.rest_window) at the static
// rate; at the mobile rate 75 τ_s of rearranging and temporary holds per e-fold of Θ (a figure
// recorded from the reproduction runs, which took 25 ... 204) plus the failing hold: to the horizon t_max (the motion is permanent when
// still mobile t_max after the hold's start, protocol A's clock), or t_hold_max where that early
// verdict is set (a bed that never fails ends at theta_max without it). Fixed: t_max.
struct RunCost {
  double static_time = 0;  // tau_s at the static rate
  double mobile_time = 0;  // tau_s at the mobile rate
  double steps = 0;
  double particle_steps = 0;
  double core_seconds = 0;
};

struct PlanCost {
  std::string name;              // the plan file, as given
  std::size_t runs = 0;
  double particle_steps = 0;
  double core_seconds = 0;
  double longest_chain_seconds = 0;  // core-seconds of the costliest point x replica chain
};

RunCost estimate_run(const ParamSet& config, const Throughput& rates);
PlanCost estimate_plan(const std::string& name, const std::vector<PlannedRun>& runs,
                       const Throughput& rates);

// Wall seconds of a plan on P cores (local --jobs P, or P MPI ranks with one run each): the larger
// of core-seconds / P and the longest chain (chained runs wait for their upstream run).
double wall_seconds_on(const PlanCost& cost, int cores);

// Rates measured on this machine, recorded in the source (docs/sweep.md says when and how).
Throughput recorded_throughput();
// "STATIC,MOBILE" in particle-steps per core-second.
Throughput parse_throughput(const std::string& text);
// From `shields bench --json` output: the full_static and full_mobile cases' per-CPU-second rates.
Throughput throughput_from_bench_json(const std::string& path);

// The cost table: one line per plan, a total line when there are several, and the wall time on
// each of `cores`.
std::string format_costs(const std::vector<PlanCost>& plans, const Throughput& rates,
                         const std::vector<int>& cores);

}  // namespace shields::sweep
