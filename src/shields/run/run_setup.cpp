#include "shields/run/run_setup.hpp"

#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "shields/engine/placement.hpp"
#include "shields/io/state_file.hpp"
#include "shields/run/registry.hpp"
#include "shields/run/run_outputs.hpp"

namespace shields {

namespace {

// Whether run.protocol continues a bed (protocol B: registry.hpp).
bool continues_a_bed(const ParamSet& params) {
  const ProtocolEntry* e = find_protocol(params.string("run.protocol"));
  return e && e->continues_a_bed;
}

// The grains of run.start_from, read and checked against the given configuration (its size ratio,
// and its width for a state file without one), positions into [0, W); theta: the Θ it was made at,
// where it says.
struct StartBed {
  State state;
  std::optional<double> theta;
};

StartBed start_bed(const ParamSet& given) {
  const double size_ratio = given.real("system.size_ratio");
  io::LoadedState loaded = io::load_start_state(given.string("run.start_from"), size_ratio);
  if (loaded.state.width <= 0) loaded.state.width = given.real("system.width");
  io::check_start_state(loaded, size_ratio);
  for (auto& x : loaded.state.x) x -= loaded.state.width * std::floor(x / loaded.state.width);
  return {std::move(loaded.state), loaded.theta};
}

// The configuration of a run from `bed`: the given one with the bed's system.n, system.width,
// system.large_fraction and, for a protocol that continues a bed, its start Θ as model.theta
// (run.theta_start, else the Θ the bed was made at).
ParamSet resolved_configuration(const ParamSet& given, const StartBed& bed) {
  ParamSet resolved = given;
  std::int64_t n_large = 0;
  for (auto s : bed.state.species) n_large += s;
  const auto n = static_cast<std::int64_t>(bed.state.size());
  resolved.set("system.n", n, "run.start_from");
  resolved.set("system.width", bed.state.width, "run.start_from");
  resolved.set("system.large_fraction", static_cast<double>(n_large) / static_cast<double>(n),
               "run.start_from");
  if (continues_a_bed(given)) {
    double theta0 = given.real("run.theta_start");
    if (theta0 <= 0) theta0 = bed.theta.value_or(0.0);
    if (theta0 <= 0)
      throw Error(fmt::format("protocol {} needs a start Θ > 0: the start state was made at "
                              "Θ = 0; set run.theta_start",
                              given.string("run.protocol")));
    resolved.set("model.theta", theta0, "run.theta_start");
  }
  return resolved;
}

}  // namespace

RunSetup setup_run(const ParamSet& given) {
  const bool from_a_bed = !given.string("run.start_from").empty();
  if (continues_a_bed(given) && !from_a_bed)
    throw Error(fmt::format("run.protocol = \"{}\" needs run.start_from (a protocol-A run "
                            "directory or a state file)",
                            given.string("run.protocol")));
  std::optional<StartBed> bed;
  if (from_a_bed) bed = start_bed(given);
  ParamSet params = bed ? resolved_configuration(given, *bed) : given;
  const Model model = Model::from_params(params);
  check_output_intervals(params, model.dt);
  // The protocol's own settings, checked before anything is written; the run loop runs it.
  std::unique_ptr<Protocol> protocol = make_protocol(params, model);
  Simulation sim(model, bed ? std::move(bed->state) : random_placement(model));
  sim.set_threads(static_cast<int>(params.integer("run.threads")));
  return RunSetup{std::move(params), std::move(sim), std::move(protocol)};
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
