#include "shields/protocols/run_checkpoint.hpp"

#include <fmt/format.h>

#include "shields/model/error.hpp"

namespace shields {

std::string protocol_section(const Protocol& protocol) { return "protocol." + protocol.name(); }

io::Checkpoint simulation_checkpoint(const ParamSet& params, const Simulation& sim,
                                     double wall_seconds) {
  io::Checkpoint c;
  io::RunInfo run;
  run.config_toml = params.to_toml();
  run.step = sim.step_count();
  run.dt = sim.model().dt;
  run.theta = sim.model().theta;
  run.wall_seconds = wall_seconds;
  io::put_run(c, run);
  io::put_state(c, sim.state(), sim.neighbor_list().x_ref(), sim.neighbor_list().y_ref());
  if (sim.model().frictional()) io::put_contacts(c, sim.keyed_history());
  if (const FluidColumn* f = sim.fluid_column()) {
    io::CheckpointSection& s = c.section("fluid");
    s.put_vector("u", f->face_velocity());
    s.put_vector("phi", f->cell_solid_fraction());
    s.put_vector("drag", f->face_drag());
    s.put("tau", f->applied_stress());
  }
  return c;
}

void write_run_checkpoint(const std::filesystem::path& path, const ParamSet& params,
                          const Simulation& sim, double wall_seconds,
                          std::int64_t neighbor_list_builds, RunOutputs& outputs,
                          const Protocol& protocol) {
  io::Checkpoint c = simulation_checkpoint(params, sim, wall_seconds);
  c.section("run").put("neighbor_list_builds", neighbor_list_builds);
  outputs.save(c);
  protocol.save(c.section(protocol_section(protocol)));
  io::write_checkpoint(path, c);
}

namespace {

Simulation restored_simulation(const io::Checkpoint& c, const io::RunInfo& run,
                               const ParamSet& params) {
  Model model = Model::from_params(params);
  model.set_theta(run.theta);
  io::StateRecord s = io::get_state(c);
  if (s.state.size() != static_cast<std::size_t>(model.n) || run.dt != model.dt)
    throw Error(fmt::format("checkpoint '{}' does not match its own configuration", c.source));
  if (model.frictional() && !c.has_section("contacts"))
    throw Error(fmt::format("checkpoint '{}' of a frictional run has no contact history "
                            "(section 'contacts')",
                            c.source));
  Simulation sim(model, std::move(s.state), std::move(s.list_x), std::move(s.list_y), run.step,
                 io::get_contacts(c));
  sim.set_threads(static_cast<int>(params.integer("run.threads")));
  if (model.coupled_fluid()) {
    if (!c.has_section("fluid"))
      throw Error(fmt::format("checkpoint '{}' of a run with the coupled fluid has no fluid "
                              "column (section 'fluid')",
                              c.source));
    const io::CheckpointSection& f = c.section("fluid");
    sim.restore_fluid(f.get_vector<double>("u"), f.get_vector<double>("phi"),
                      f.get_vector<double>("drag"), f.get<double>("tau"));
  }
  return sim;
}

}  // namespace

CheckpointedRun read_run_checkpoint(const std::filesystem::path& path) {
  io::Checkpoint c = io::read_checkpoint(path);
  const io::RunInfo run = io::get_run(c);
  ParamSet params = ParamSet::from_toml_string(run.config_toml, path.string() + " (configuration)");
  Simulation sim = restored_simulation(c, run, params);
  const auto& run_section = c.section("run");
  const std::int64_t builds = run_section.has("neighbor_list_builds")
                                  ? run_section.get<std::int64_t>("neighbor_list_builds")
                                  : sim.neighbor_list().builds();
  return CheckpointedRun{std::move(c), std::move(params), std::move(sim), run.wall_seconds, builds};
}

}  // namespace shields
