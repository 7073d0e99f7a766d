#include "shields/run/run_summary.hpp"

#include <fmt/format.h>

#include "shields/base/error.hpp"
#include "shields/model/result_schema.hpp"
#include "shields/run/observers.hpp"
#include "shields/version.hpp"

namespace shields {

namespace {

// summary.json built field by field against the result schema.
class SummaryBuilder {
 public:
  explicit SummaryBuilder(std::string protocol) : protocol_(std::move(protocol)) {}
  void set(const std::string& path, nlohmann::json value) {
    const ResultField* f = result_field(path);
    if (!f)
      throw Error(fmt::format("internal: summary field '{}' is not in the result schema", path));
    if (f->protocols != "all" && f->protocols.find(protocol_) == std::string::npos)
      throw Error(fmt::format("internal: protocol {} sets '{}', declared for {}", protocol_, path,
                              f->protocols));
    values_[path] = std::move(value);
  }
  // Every field of the schema: its value, or null (an empty array for JSON fields).
  nlohmann::json to_json() const {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& f : result_schema()) {
      const auto it = values_.find(f.path);
      if (f.optional && it == values_.end()) continue;  // only in the runs that set it
      const nlohmann::json v = it != values_.end() ? it->second
                               : f.type == "JSON"   ? nlohmann::json::array()
                                                    : nlohmann::json(nullptr);
      j[nlohmann::json::json_pointer(fmt::format("/{}", pointer(f.path)))] = v;
    }
    return j;
  }

 private:
  static std::string pointer(std::string path) {
    for (auto& c : path)
      if (c == '.') c = '/';
    return path;
  }
  std::string protocol_;
  std::map<std::string, nlohmann::json> values_;
};

}  // namespace

nlohmann::json run_summary(const ParamSet& params, Simulation& sim, const Protocol& protocol,
                           const RunPerformance& perf, const nlohmann::json& optional) {
  const Model& m = sim.model();
  const auto& o = sim.observables();
  SummaryBuilder s(protocol.name());
  s.set("shields_version", version);
  s.set("protocol", params.string("run.protocol"));
  s.set("status", protocol.status());
  s.set("steps", sim.step_count());
  s.set("simulated_time", sim.time());
  s.set("dt", m.dt);
  s.set("n", m.n);
  s.set("width", m.width);
  s.set("theta", sim.theta());
  s.set("gamma", m.gamma);
  s.set("b", m.b);
  s.set("reynolds", Model::particle_reynolds(m.rep_factor, sim.theta(), m.gamma));  // at the final Θ
  s.set("lens", sim.uses_lens_tables() ? "table" : "exact");
  nlohmann::json own = nlohmann::json::object();
  protocol.results(own);
  for (const auto& [key, value] : own.items()) s.set(fmt::format("results.{}", key), value);
  for (const Observable& ob : step_observables) {  // model/observables.hpp
    if (!ob.catalog) continue;
    if (ob.count) s.set(fmt::format("results.final.{}", ob.name), ob.count(o));
    else s.set(fmt::format("results.final.{}", ob.name), ob.real(o));
  }
  s.set("results.final.surface_height", surface_height(sim));
  const double rate = perf.session_wall_seconds > 0
                          ? static_cast<double>(perf.steps_this_session) *
                                static_cast<double>(m.n) / perf.session_wall_seconds
                          : 0.0;
  s.set("performance.wall_seconds", perf.wall_seconds);
  s.set("performance.particle_steps_per_second", rate);
  s.set("performance.neighbor_list_builds", perf.neighbor_list_builds);
  for (const auto& [key, value] : optional.items()) s.set(key, value);
  return s.to_json();
}

}  // namespace shields
