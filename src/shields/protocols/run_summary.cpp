#include "shields/protocols/run_summary.hpp"

#include "shields/protocols/observers.hpp"
#include "shields/version.hpp"

namespace shields {

nlohmann::json run_summary(const ParamSet& params, Simulation& sim, const Protocol& protocol,
                           const RunPerformance& perf) {
  const Model& m = sim.model();
  const auto& o = sim.observables();
  nlohmann::json j;
  j["shields_version"] = version;
  j["protocol"] = params.string("run.protocol");
  j["status"] = protocol.status();
  j["steps"] = sim.step_count();
  j["simulated_time"] = sim.time();
  j["dt"] = m.dt;
  j["n"] = m.n;
  j["width"] = m.width;
  j["theta"] = m.theta;
  j["gamma"] = m.gamma;
  j["b"] = m.b;
  j["reynolds"] = m.reynolds();
  nlohmann::json r;
  for (const char* field : {"t_stop", "theta_failure", "failure_depth", "mobilization_time"})
    r[field] = nullptr;
  r["events"] = nlohmann::json::array();
  protocol.results(r);
  r["final"] = {{"mean_vx", o.mean_vx},
                {"a_max", o.a_max},
                {"max_speed", o.max_speed},
                {"kinetic_energy", o.kinetic_energy},
                {"contacts", o.contacts},
                {"surface_height", surface_height(sim.state().y, sim.phi(), 1.0)}};
  j["results"] = r;
  const double rate = perf.session_wall_seconds > 0
                          ? static_cast<double>(perf.steps_this_session) *
                                static_cast<double>(m.n) / perf.session_wall_seconds
                          : 0.0;
  j["performance"] = {{"wall_seconds", perf.wall_seconds},
                      {"particle_steps_per_second", rate},
                      {"neighbor_list_builds", perf.neighbor_list_builds}};
  return j;
}

}  // namespace shields
