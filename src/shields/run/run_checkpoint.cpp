#include "shields/run/run_checkpoint.hpp"

#include <cmath>

#include <fmt/format.h>

#include "shields/engine/state_check.hpp"
#include "shields/base/error.hpp"

namespace shields {

std::string protocol_section(const Protocol& protocol) { return "protocol." + protocol.name(); }

io::Checkpoint simulation_checkpoint(const ParamSet& params, const Simulation& sim,
                                     double wall_seconds) {
  io::Checkpoint c;
  io::RunInfo run;
  run.config_toml = params.to_toml();
  run.step = sim.step_count();
  run.dt = sim.model().dt;
  run.theta = sim.theta();
  run.wall_seconds = wall_seconds;
  io::put_run(c, run);
  io::put_state(c, sim.state(), sim.neighbor_list().x_ref(), sim.neighbor_list().y_ref());
  if (sim.model().frictional()) io::put_contacts(c, sim.keyed_history());
  if (const LazyPhi* cache = sim.phi_cache()) {  // φ only where it changes (engine/lazy_phi.hpp)
    io::CheckpointSection& s = c.section("phi");
    s.put_vector("phi", sim.cached_phi());
    s.put_vector("bound", cache->bounds());
    s.put("full_steps_left", cache->full_steps_left());
    s.put("backoff", cache->backoff());
  }
  if (const FluidColumn* f = sim.fluid_column()) {
    io::CheckpointSection& s = c.section("fluid");
    s.put_vector("u", f->face_velocity());
    s.put_vector("phi", f->cell_solid_fraction());
    s.put_vector("drag", f->face_drag());
    s.put("tau", f->applied_stress());
  }
  if (const Eddies* e = sim.eddies()) {  // turbulent fluctuations (engine/eddies.hpp)
    io::CheckpointSection& s = c.section("eddies");
    s.put_vector("index", e->index());
    s.put_vector("end", e->end());
  }
  return c;
}

void write_run_checkpoint(const std::filesystem::path& path, const ParamSet& params,
                          const Simulation& sim, double wall_seconds,
                          std::int64_t neighbor_list_builds, RunOutputs& outputs,
                          const Protocol& protocol,
                          const std::function<void(io::Checkpoint&)>& extra) {
  io::Checkpoint c = simulation_checkpoint(params, sim, wall_seconds);
  c.section("run").put("neighbor_list_builds", neighbor_list_builds);
  outputs.save(c);
  protocol.save(c.section(protocol_section(protocol)));
  if (extra) extra(c);
  io::write_checkpoint(path, c);
}

namespace {

// A checkpoint is checked as a start state is (engine/state_check.hpp, the parameter ranges of
// `shields params`) before anything is restored or written: a valid checksum says only that the
// file is as written, not that what was written is a bed (README "Failure behaviour").
void check_checkpoint_content(const io::Checkpoint& c, const io::RunInfo& run,
                              const ParamSet& params, const Model& model,
                              const io::StateRecord& s, const std::vector<KeyedContact>& contacts) {
  auto refuse = [&](const std::string& why) {
    throw Error(fmt::format("checkpoint '{}' is unusable: {}", c.source, why));
  };
  if (run.step < 0) refuse(fmt::format("step {} is negative", run.step));
  if (!(run.dt == model.dt))
    refuse(fmt::format("its time step {} is not its configuration's dt = {}", run.dt, model.dt));
  if (!(run.wall_seconds >= 0) || !std::isfinite(run.wall_seconds))
    refuse(fmt::format("wall time {} is not a finite number >= 0", run.wall_seconds));
  {
    ParamSet check = params;  // Θ within model.theta's range, as the configuration's would be
    try {
      check.set("model.theta", run.theta, "checkpoint");
      Model::from_params(check);
    } catch (const Error& e) {
      refuse(fmt::format("its Θ = {}: {}", run.theta, e.what()));
    }
  }
  const std::size_t n = s.state.size();
  if (n != static_cast<std::size_t>(model.n))
    refuse(fmt::format("it holds {} grains, its configuration system.n = {}", n, model.n));
  if (!(s.state.width == model.width))
    refuse(fmt::format("its width {} is not its configuration's system.width = {}", s.state.width,
                       model.width));
  std::vector<bool> seen(n, false);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t id = s.state.id[i];
    if (id < 0 || static_cast<std::size_t>(id) >= n || seen[static_cast<std::size_t>(id)])
      refuse(fmt::format("grain ids are not 0 to {} each once (id {} at index {})", n - 1, id, i));
    seen[static_cast<std::size_t>(id)] = true;
    if (!std::isfinite(s.list_x[i]) || !std::isfinite(s.list_y[i]))
      refuse(fmt::format("grain id {}: its neighbour-list position is not finite", id));
  }
  check_state(s.state, model.size_ratio, start_state_limits, [&](std::size_t i) {
    return fmt::format("checkpoint '{}': grain id {}", c.source, s.state.id[i]);
  });
  // A run stops as a numerical blow-up when a grain moves more than Model::max_grain_step D_s in
  // a step (run/run_setup.cpp, check_numerics); a grain's surface spinning as fast is as far out
  // of what the step resolves. So a checkpoint of a run holds neither.
  for (std::size_t i = 0; i < n; ++i) {
    const double speed = std::hypot(s.state.vx[i], s.state.vy[i]);
    const double radius = 0.5 * model.species[s.state.species[i]].diameter;
    if (!(speed * model.dt <= Model::max_grain_step) ||
        !(std::abs(s.state.omega[i]) * radius * model.dt <= Model::max_grain_step))
      refuse(fmt::format("grain id {} has speed {:.6g} and spin {:.6g}: it would move {:.3g} D_s "
                         "and its surface {:.3g} D_s in one step, more than the {} a run "
                         "resolves",
                         s.state.id[i], speed, s.state.omega[i], speed * model.dt,
                         std::abs(s.state.omega[i]) * radius * model.dt, Model::max_grain_step));
  }
  // The Coulomb limit keeps a tangential spring far below a grain diameter (docs/model.md
  // "Friction"); ten large diameters is beyond any bed.
  const double max_spring = 10.0 * model.size_ratio;
  for (const KeyedContact& k : contacts) {
    auto grain = [&](std::int64_t g, bool wall_ok) {
      return (wall_ok && g == wall_partner) || (g >= 0 && static_cast<std::size_t>(g) < n);
    };
    if (!grain(k.first, false) || !grain(k.second, true) || k.first == k.second)
      refuse(fmt::format("a contact names grains {} and {} (ids are 0 to {}, {} the wall)", k.first,
                         k.second, n - 1, wall_partner));
    if (!std::isfinite(k.history.spring) || !std::isfinite(k.history.force) ||
        std::abs(k.history.spring) > max_spring)
      refuse(fmt::format("the contact of grains {} and {} has spring {} and force {} (finite, "
                         "|spring| <= {} needed)",
                         k.first, k.second, k.history.spring, k.history.force, max_spring));
  }
}

// The eddies of a run with turbulent fluctuations: an index and an end time per grain (the
// normals are drawn again from them, engine/eddies.hpp).
void restore_eddies(const io::Checkpoint& c, Simulation& sim) {
  if (!c.has_section("eddies"))
    throw Error(fmt::format("checkpoint '{}' of a run with turbulence.fluctuations = "
                            "'random_walk' has no eddies (section 'eddies')",
                            c.source));
  const io::CheckpointSection& e = c.section("eddies");
  std::vector<std::int64_t> index = e.get_vector<std::int64_t>("index");
  std::vector<double> end = e.get_vector<double>("end");
  const std::size_t n = sim.state().size();
  if (index.size() != n || end.size() != n)
    throw Error(fmt::format("checkpoint '{}' is unusable: its eddies hold {} indices and {} end "
                            "times for {} grains",
                            c.source, index.size(), end.size(), n));
  for (std::size_t i = 0; i < n; ++i)
    if (index[i] < 0 || !std::isfinite(end[i]))
      throw Error(fmt::format("checkpoint '{}' is unusable: grain {} has eddy index {} and end "
                              "time {} (an index >= 0 and a finite time needed)",
                              c.source, sim.state().id[i], index[i], end[i]));
  sim.restore_eddies(std::move(index), std::move(end));
}

Simulation restored_simulation(const io::Checkpoint& c, const io::RunInfo& run,
                               const ParamSet& params) {
  Model model = Model::from_params(params);
  io::StateRecord s = io::get_state(c);
  std::vector<KeyedContact> contacts = io::get_contacts(c);
  check_checkpoint_content(c, run, params, model, s, contacts);
  model.set_theta(run.theta);
  if (model.frictional() && !c.has_section("contacts"))
    throw Error(fmt::format("checkpoint '{}' of a frictional run has no contact history "
                            "(section 'contacts')",
                            c.source));
  Simulation sim(model, std::move(s.state), std::move(s.list_x), std::move(s.list_y), run.step,
                 std::move(contacts));
  sim.set_threads(static_cast<int>(params.integer("run.threads")));
  if (sim.phi_cache()) {
    if (!c.has_section("phi"))
      throw Error(fmt::format("checkpoint '{}' of a run with model.phi_tolerance > 0 has no φ "
                              "cache (section 'phi')",
                              c.source));
    const io::CheckpointSection& f = c.section("phi");
    std::vector<double> phi = f.get_vector<double>("phi"), bound = f.get_vector<double>("bound");
    if (phi.size() != sim.state().size() || bound.size() != sim.state().size())
      throw Error(fmt::format("checkpoint '{}' is unusable: its φ cache holds {} and {} values "
                              "for {} grains",
                              c.source, phi.size(), bound.size(), sim.state().size()));
    for (std::size_t i = 0; i < phi.size(); ++i)
      if (!(std::isfinite(phi[i]) && phi[i] >= 0 && bound[i] >= 0 &&
            bound[i] <= sim.model().phi_tolerance))
        throw Error(fmt::format("checkpoint '{}' is unusable: grain {} of its φ cache has φ = {} "
                                "and bound {} (finite, >= 0, bound <= model.phi_tolerance = {})",
                                c.source, sim.state().id[i], phi[i], bound[i],
                                sim.model().phi_tolerance));
    const auto full_left = f.get<std::int64_t>("full_steps_left");
    const auto backoff = f.get<std::int64_t>("backoff");
    if (full_left < 0 || full_left >= LazyPhi::max_backoff || backoff < 1 ||
        backoff > LazyPhi::max_backoff)
      throw Error(fmt::format("checkpoint '{}' is unusable: its φ cache's mode ({}, {}) is out "
                              "of range",
                              c.source, full_left, backoff));
    sim.restore_phi_cache(std::move(phi), std::move(bound), full_left, backoff);
  }
  if (model.coupled_fluid()) {
    if (!c.has_section("fluid"))
      throw Error(fmt::format("checkpoint '{}' of a run with the coupled fluid has no fluid "
                              "column (section 'fluid')",
                              c.source));
    const io::CheckpointSection& f = c.section("fluid");
    for (const char* name : {"u", "phi", "drag"})
      for (double v : f.get_vector<double>(name))
        if (!std::isfinite(v))
          throw Error(fmt::format("checkpoint '{}' is unusable: its fluid column's '{}' holds {}",
                                  c.source, name, v));
    if (!std::isfinite(f.get<double>("tau")))
      throw Error(fmt::format("checkpoint '{}' is unusable: its fluid stress is not finite",
                              c.source));
    sim.restore_fluid(f.get_vector<double>("u"), f.get_vector<double>("phi"),
                      f.get_vector<double>("drag"), f.get<double>("tau"));
  }
  if (model.turbulence.on) restore_eddies(c, sim);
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
  // At most one build a step, and the first: a count outside that no run wrote.
  if (builds < 0 || builds > run.step + 1)
    throw Error(fmt::format("checkpoint '{}' is unusable: its neighbour-list build count {} is "
                            "not 0 to {} (a run at step {} cannot have made it)",
                            c.source, builds, run.step + 1, run.step));
  return CheckpointedRun{std::move(c), std::move(params), std::move(sim), run.wall_seconds, builds};
}

}  // namespace shields
