// A plan expanded into its runs (expand_plan, point_key), and the notes on the runs' horizons.
#include <algorithm>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "shields/base/error.hpp"
#include "shields/model/protocol_table.hpp"
#include "shields/sweep/hash.hpp"
#include "shields/sweep/plan.hpp"

namespace shields::sweep {

std::string point_key(const std::vector<std::pair<std::string, ParamValue>>& values) {
  std::vector<std::pair<std::string, std::string>> items;
  for (const auto& [name, v] : values) items.emplace_back(name, format_value(v));
  std::sort(items.begin(), items.end());
  std::string key;
  for (const auto& [name, v] : items) key += name + "=" + v + "\n";
  return key;
}

std::vector<std::string> horizon_notes(const std::vector<PlannedRun>& runs) {
  std::set<double> a_horizons, b_horizons;
  std::size_t early = 0;
  for (const auto& run : runs) {
    const StudyRole role = role_of(run.config.string("run.protocol"));
    if (role == StudyRole::Cessation && run.config.real("model.theta") > 0)
      a_horizons.insert(run.config.real("run.t_max"));
    if (role == StudyRole::Onset) {
      b_horizons.insert(run.config.real("run.t_max"));
      if (run.config.real("run.t_hold_max") > 0) ++early;
    }
  }
  std::vector<std::string> notes;
  if (!a_horizons.empty() && !b_horizons.empty() && a_horizons != b_horizons)
    notes.push_back(fmt::format(
        "protocol B's permanence horizon (run.t_max = {} tau_s from each hold's start) is not "
        "protocol A's (run.t_max = {} tau_s at theta > 0): 'permanent' and 'never stopped' are "
        "decided over different times (docs/protocols.md, Permanence)",
        fmt::join(b_horizons, ", "), fmt::join(a_horizons, ", ")));
  if (early > 0)
    notes.push_back(fmt::format(
        "{} protocol-B run(s) use the early verdict run.t_hold_max > 0: permanence before the "
        "horizon, biased toward low theta_f and short t_m (docs/protocols.md, Permanence)",
        early));
  return notes;
}

std::vector<PlannedRun> expand_plan(const Plan& plan) {
  // Counted in floating point before anything is allocated: every run holds its resolved
  // configuration in memory (a few kB) and becomes a catalog row.
  double n_runs = static_cast<double>(plan.replicas) * static_cast<double>(plan.chain.size());
  for (const auto& axis : plan.axes) n_runs *= static_cast<double>(axis.values.size());
  if (n_runs > static_cast<double>(max_plan_runs))
    throw Error(fmt::format("{}: the plan expands to {} runs (points x replicas x chain "
                            "steps), more than the {} a plan may hold (each run is a resolved "
                            "configuration in memory and a catalog row): split it into several "
                            "plans",
                            plan.source.string(),
                            n_runs < 1e15 ? fmt::format("{:.0f}", n_runs) : fmt::format("{:.4g}", n_runs),
                            max_plan_runs));
  std::size_t n_points = 1;
  for (const auto& axis : plan.axes) n_points *= axis.values.size();
  const bool seed_axis = std::any_of(plan.axes.begin(), plan.axes.end(), [](const Axis& a) {
    const auto names = a.params();
    return std::find(names.begin(), names.end(), "system.seed") != names.end();
  });
  std::vector<PlannedRun> runs;
  runs.reserve(n_points * plan.replicas * plan.chain.size());
  std::set<std::string> ids;
  std::vector<std::size_t> digit(plan.axes.size(), 0);
  for (std::size_t p = 0; p < n_points; ++p) {
    // Mixed-radix digits, the first axis most significant (varies slowest).
    std::size_t rest = p;
    for (std::size_t a = plan.axes.size(); a-- > 0;) {
      digit[a] = rest % plan.axes[a].values.size();
      rest /= plan.axes[a].values.size();
    }
    std::vector<std::pair<std::string, ParamValue>> values;
    ParamSet point_config = plan.base;
    for (std::size_t a = 0; a < plan.axes.size(); ++a)
      for (auto& [name, value] : plan.axes[a].assignments(digit[a])) {
        point_config.set(name, value, plan.axes[a].where);
        values.emplace_back(std::move(name), std::move(value));
      }
    const std::uint64_t hash = fnv1a64(point_key(values));

    for (int r = 0; r < plan.replicas; ++r) {
      std::uint64_t seed;
      switch (plan.seed_mode) {
        case SeedMode::PerPoint: seed = derive_seed(plan.seed, hash, r); break;
        case SeedMode::Shared: seed = derive_seed(plan.seed, 0, r); break;
        default: seed = plan.seed; break;
      }
      if (seed_axis) seed = static_cast<std::uint64_t>(point_config.integer("system.seed"));
      for (std::size_t s = 0; s < plan.chain.size(); ++s) {
        const ChainStep& step = plan.chain[s];
        PlannedRun run;
        run.index = runs.size();
        run.point = p;
        run.point_hash = hash;
        run.replica = r;
        run.step_index = s;
        run.step = step.name;
        run.point_values = values;
        run.seed = seed;
        run.id = fmt::format("p{:012x}-r{}-{}", hash >> 16, r, step.name);
        if (!step.from.empty()) {
          run.upstream = fmt::format("p{:012x}-r{}-{}", hash >> 16, r, step.from);
          run.when = step.when;
        }
        run.config = point_config;
        for (const auto& [name, value] : step.settings) run.config.set(name, value, step.where);
        run.config.set("system.seed", static_cast<std::int64_t>(seed), plan.source.string());
        if (!ids.insert(run.id).second)
          throw Error(fmt::format("{}: two runs share the id {} (hash collision: change an axis "
                                  "value slightly)",
                                  plan.source.string(), run.id));
        runs.push_back(std::move(run));
      }
    }
  }
  return runs;
}

}  // namespace shields::sweep
