#include "shields/run/run_setup.hpp"

#include <cmath>

#include <fmt/format.h>

#include "shields/engine/placement.hpp"
#include "shields/io/state_file.hpp"
#include "shields/run/protocol.hpp"
#include "shields/run/registry.hpp"
#include "shields/run/run_outputs.hpp"

namespace shields {

namespace {

// Whether run.protocol continues a bed (protocol B: registry.hpp).
bool continues_a_bed(const ParamSet& params) {
  const ProtocolEntry* e = find_protocol(params.string("run.protocol"));
  return e && e->continues_a_bed;
}

// The grains of run.start_from; sets system.n, system.width, system.large_fraction (and, for a
// protocol that continues a bed, model.theta) from them.
State start_state(ParamSet& params, const Model& model) {
  const std::string& start_from = params.string("run.start_from");
  io::LoadedState loaded = io::load_start_state(start_from, model.size_ratio);
  if (loaded.state.width <= 0) loaded.state.width = model.width;
  io::check_start_state(loaded, model.size_ratio);
  std::int64_t n_large = 0;
  for (auto s : loaded.state.species) n_large += s;
  params.set("system.n", static_cast<std::int64_t>(loaded.state.size()), "run.start_from");
  params.set("system.width", loaded.state.width, "run.start_from");
  params.set("system.large_fraction",
             static_cast<double>(n_large) / static_cast<double>(loaded.state.size()),
             "run.start_from");
  if (continues_a_bed(params)) {
    double theta0 = params.real("run.theta_start");
    if (theta0 <= 0) theta0 = loaded.theta.value_or(0.0);
    if (theta0 <= 0)
      throw Error(fmt::format("protocol {} needs a start Θ > 0: the start state was made at "
                              "Θ = 0; set run.theta_start",
                              params.string("run.protocol")));
    params.set("model.theta", theta0, "run.theta_start");
  }
  // Positions into [0, W).
  for (auto& x : loaded.state.x) x -= loaded.state.width * std::floor(x / loaded.state.width);
  return std::move(loaded.state);
}

}  // namespace

RunSetup setup_run(ParamSet params) {
  Model model = Model::from_params(params);
  State initial;
  if (continues_a_bed(params) && params.string("run.start_from").empty())
    throw Error(fmt::format("run.protocol = \"{}\" needs run.start_from (a protocol-A run "
                            "directory or a state file)",
                            params.string("run.protocol")));
  if (!params.string("run.start_from").empty()) {
    initial = start_state(params, model);
    model = Model::from_params(params);
  } else {
    initial = random_placement(model);
  }
  check_output_intervals(params, model.dt);
  make_protocol(params, model);  // the protocol's own settings, checked before anything is written
  Simulation sim(model, std::move(initial));
  sim.set_threads(static_cast<int>(params.integer("run.threads")));
  return RunSetup{std::move(params), std::move(sim)};
}

void check_numerics(const Simulation& sim) {
  const auto& o = sim.observables();
  // A grain moving more than Model::max_grain_step D_s in one step is a runaway: the step no
  // longer resolves its contacts (README "Failure behaviour").
  const double step_length = o.max_speed * sim.model().dt;
  if (!std::isfinite(o.a_max) || !std::isfinite(o.kinetic_energy) || !(step_length <= Model::max_grain_step))
    throw NumericalError(fmt::format(
        "numerical blow-up at t = {:.6g} (step {}): a_max = {}, max speed = {} (a grain moves "
        "{:.3g} D_s per step, at most {} allowed); reduce run.dt_fraction or check the stiffness",
        sim.time(), sim.step_count(), o.a_max, o.max_speed, step_length, Model::max_grain_step));
}

}  // namespace shields
