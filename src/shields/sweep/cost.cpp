#include "shields/sweep/cost.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "shields/base/error.hpp"
#include "shields/base/durable_file.hpp"
#include "shields/model/model.hpp"

namespace shields::sweep {

namespace {

// kRelaxationPerEfold: the rearranging and temporary holds of protocol B, per e-fold of Θ on the
// ramp from theta_start to theta_max (per unit of ln Θ: a finer ramp has more, shorter
// rearrangements). The B runs of the small, medium and convergence sweeps (b = 4, Γ = 0.1 ... 2,
// W = 6.25 ... 50, ramp fractions 0.005 ... 0.02) spent 25 ... 204 τ_s per e-fold beyond their
// check windows and final hold, median 76 (docs/sweep.md, Costs).
constexpr double kRelaxationPerEfold = 75.0;  // τ_s

// Settling at Θ = 0 (protocol A, the first step of the onset chains and the Θ = 0 runs of the
// cessation plans): a bed comes to rest within max(kSettleMin, kSettleOverGamma / Γ) τ_s, not at
// t_max. The medium and small reproduction runs (b = 4, N = 200) spent 200 τ_s on average at
// Γ = 0.1, 90 at Γ = 0.24 and 0.25, 57–60 at Γ = 0.5 ... 2 (docs/sweep.md, Costs).
constexpr double kSettleOverGamma = 20.0;  // τ_s · Γ
constexpr double kSettleMin = 60.0;        // τ_s

// Simulated time of one run at the static and at the mobile rate (see RunCost).
std::pair<double, double> protocol_times(const ParamSet& config, const Model& model) {
  const std::string protocol = config.string("run.protocol");
  const double t_max = config.real("run.t_max");
  if (protocol == "A" && config.real("model.theta") == 0.0) {
    const double gamma = config.real("model.gamma");
    const double settle = gamma > 0 ? std::max(kSettleMin, kSettleOverGamma / gamma) : t_max;
    return {0.0, std::min(t_max, settle)};
  }
  if (protocol != "B") return {0.0, t_max};
  double theta0 = config.real("run.theta_start");
  if (theta0 <= 0) theta0 = config.real("model.theta");
  const double theta_max = config.real("run.theta_max");
  const double ramp = config.real("run.ramp_fraction");
  // A level lasts its check window, or with a rest window (model.rest_window) at least a block.
  const double window = std::max(config.real("run.check_window") * model.collision_time,
                                 model.rest_window);
  if (theta0 <= 0 || theta0 >= theta_max) return {window, 0.0};  // never raised: one window
  const double levels = std::ceil(std::log(theta_max / theta0) / std::log1p(ramp));
  // The failing hold: to the horizon t_max (permanence on protocol A's clock), or the early
  // verdict t_hold_max where that is set.
  const double t_hold_max = config.real("run.t_hold_max");
  const double final_hold = t_hold_max > 0 ? std::min(t_hold_max, t_max) : t_max;
  return {levels * window, std::log(theta_max / theta0) * kRelaxationPerEfold + final_hold};
}

std::string hours(double seconds) { return fmt::format("{:.3g}", seconds / 3600.0); }

}  // namespace

RunCost estimate_run(const ParamSet& config, const Throughput& rates) {
  if (!(rates.static_rate > 0) || !(rates.mobile_rate > 0))
    throw Error("cost estimate: the throughput must be > 0 particle-steps per core-second");
  const Model model = Model::from_params(config);
  const auto [t_static, t_mobile] = protocol_times(config, model);
  const double n = static_cast<double>(config.integer("system.n"));
  RunCost c;
  c.static_time = t_static;
  c.mobile_time = t_mobile;
  const double s_static = std::ceil(t_static / model.dt), s_mobile = std::ceil(t_mobile / model.dt);
  c.steps = s_static + s_mobile;
  c.particle_steps = n * c.steps;
  const bool tolerant = model.phi_tolerance > 0 && model.needs_phi_every_step();
  const double fs = tolerant ? rates.tolerant_static_factor : 1.0;
  const double fm = tolerant ? rates.tolerant_mobile_factor : 1.0;
  c.core_seconds = n * s_static / (rates.static_rate * fs) + n * s_mobile / (rates.mobile_rate * fm);
  return c;
}

PlanCost estimate_plan(const std::string& name, const std::vector<PlannedRun>& runs,
                       const Throughput& rates) {
  PlanCost p;
  p.name = name;
  p.runs = runs.size();
  std::map<std::pair<std::uint64_t, int>, double> chains;  // (point, replica) -> core-seconds
  for (const auto& run : runs) {
    const RunCost c = estimate_run(run.config, rates);
    p.particle_steps += c.particle_steps;
    p.core_seconds += c.core_seconds;
    chains[{run.point_hash, run.replica}] += c.core_seconds;
  }
  for (const auto& [key, s] : chains) p.longest_chain_seconds = std::max(p.longest_chain_seconds, s);
  return p;
}

double wall_seconds_on(const PlanCost& cost, int cores) {
  if (cores < 1) throw Error("cost estimate: the number of cores must be >= 1");
  return std::max(cost.core_seconds / cores, cost.longest_chain_seconds);
}

Throughput recorded_throughput() {
  // The medium and small reproduction sweeps' catalogs, SUM(n · steps) / SUM(cpu_seconds) per
  // plan and protocol (whole `shields run` processes, observers and outputs included, CPU time of
  // user and system, Release build, the 2-core development container with nice 19 beside builds
  // and tests; b = 4, N = 200): 1.43e7 ... 1.82e7 particle-steps per core-second over ten groups
  // (protocol A settling, A at Θ > 0, B), median 1.6e7; the runs do not separate the ramps at
  // rest from the motion, and the bench beds run them at the same rate (docs/performance.md).
  // docs/sweep.md, Costs.
  return {1.6e7, 1.6e7,
          "recorded: whole shields run processes of the reproduction sweeps on the development "
          "container (docs/sweep.md, Costs); --rates or --rates-from for another machine"};
}

Throughput parse_throughput(const std::string& text) {
  const auto comma = text.find(',');
  Throughput t;
  try {
    if (comma == std::string::npos) throw std::invalid_argument("no comma");
    std::size_t used1 = 0, used2 = 0;
    t.static_rate = std::stod(text.substr(0, comma), &used1);
    t.mobile_rate = std::stod(text.substr(comma + 1), &used2);
    if (used1 != comma || used2 != text.size() - comma - 1) throw std::invalid_argument("tail");
  } catch (const std::exception&) {
    throw Error(fmt::format("--rates '{}': give STATIC,MOBILE in particle-steps per core-second, "
                            "e.g. 1.2e7,9e6",
                            text));
  }
  if (!(t.static_rate > 0) || !(t.mobile_rate > 0) || !std::isfinite(t.static_rate) ||
      !std::isfinite(t.mobile_rate))
    throw Error(fmt::format("--rates '{}': both rates must be finite and > 0", text));
  t.source = "given: --rates " + text;
  return t;
}

Throughput throughput_from_bench_json(const std::string& path) {
  check_input_file(path, "--rates-from file");  // regular files only, opened without blocking
  std::ifstream in(path);
  if (!in) throw Error(fmt::format("--rates-from '{}': cannot read the file", path));
  nlohmann::json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    throw Error(fmt::format("--rates-from '{}': not JSON ({})", path, e.what()));
  }
  Throughput t;
  double developed = 0;  // mobile_developed: the long-mobile bed, preferred to full_mobile
  if (j.is_object() && j.contains("cases") && j["cases"].is_array())
    for (const auto& c : j["cases"]) {
      if (!c.is_object() || !c.contains("name") || !c.contains("particle_steps_per_cpu_second"))
        continue;
      const auto& rate = c["particle_steps_per_cpu_second"];
      if (!rate.is_number()) continue;
      if (c["name"] == "full_static") t.static_rate = rate.get<double>();
      if (c["name"] == "full_mobile") t.mobile_rate = rate.get<double>();
      if (c["name"] == "mobile_developed") developed = rate.get<double>();
      // The tolerance's measured factors (docs/model.md §4): the bed at rest of protocol B's
      // ramps and holds, and the developed mobile bed, against the exact cases of the same run.
      const auto factor = [&](const char* name, double& f) {
        if (c["name"] == name && c.contains("speedup_vs_exact") &&
            c["speedup_vs_exact"].is_number() && c["speedup_vs_exact"].get<double>() > 0)
          f = c["speedup_vs_exact"].get<double>();
      };
      factor("ramp_static_phi_tol", t.tolerant_static_factor);
      factor("mobile_developed_phi_tol", t.tolerant_mobile_factor);
    }
  if (developed > 0) t.mobile_rate = developed;
  if (!(t.static_rate > 0) || !(t.mobile_rate > 0))
    throw Error(fmt::format("--rates-from '{}': needs the full_static and full_mobile (or mobile_developed) cases of "
                            "`shields bench --json` (particle_steps_per_cpu_second > 0)",
                            path));
  t.source = "measured: shields bench --json in " + path;
  return t;
}

std::string format_costs(const std::vector<PlanCost>& plans, const Throughput& rates,
                         const std::vector<int>& cores) {
  std::string out = fmt::format(
      "# cost estimate: protocol A runs for t_max (an upper bound: beds that stop end earlier; at "
      "theta = 0 a bed settles within max(60, 20 / Gamma) tau_s), "
      "protocol B ramps from theta_start to theta_max with {:g} tau_s of rearranging per e-fold of "
      "theta (recorded runs: 25 ... 204) and holds once to the horizon t_max (or t_hold_max, the "
      "early verdict, where set)\n"
      "# throughput {:.3g} (static) and {:.3g} (mobile) particle-steps per core-second; {}\n",
      kRelaxationPerEfold, rates.static_rate, rates.mobile_rate, rates.source);
  std::vector<std::string> header = {"plan", "runs", "particle-steps", "core-hours",
                                     "longest chain (h)"};
  for (int p : cores) header.push_back(fmt::format("wall on {} cores (h)", p));
  std::vector<std::vector<std::string>> rows;
  auto row = [&](const PlanCost& c, const std::vector<double>& walls) {
    std::vector<std::string> r = {c.name, std::to_string(c.runs),
                                  fmt::format("{:.3g}", c.particle_steps), hours(c.core_seconds),
                                  hours(c.longest_chain_seconds)};
    for (double w : walls) r.push_back(hours(w));
    rows.push_back(std::move(r));
  };
  PlanCost total;
  total.name = "total";
  std::vector<double> total_walls(cores.size(), 0.0);
  for (const auto& c : plans) {
    std::vector<double> walls;
    for (std::size_t k = 0; k < cores.size(); ++k) {
      walls.push_back(wall_seconds_on(c, cores[k]));
      total_walls[k] += walls.back();  // the plans one after another
    }
    row(c, walls);
    total.runs += c.runs;
    total.particle_steps += c.particle_steps;
    total.core_seconds += c.core_seconds;
    total.longest_chain_seconds = std::max(total.longest_chain_seconds, c.longest_chain_seconds);
  }
  if (plans.size() > 1) row(total, total_walls);
  out += format_text_table(header, rows, true);
  if (!cores.empty())
    out += "# wall on P cores: max(core-hours / P, longest chain) of each plan (local --jobs P or "
           "P MPI ranks); the total runs the plans one after another\n";
  return out;
}

}  // namespace shields::sweep
