#pragma once
// summary.json (docs/formats.md): what a finished run reports.
#include <cstdint>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "shields/engine/simulation.hpp"
#include "shields/model/params.hpp"
#include "shields/run/protocol.hpp"

namespace shields {

struct RunPerformance {
  double wall_seconds = 0;             // whole run, all sessions
  std::int64_t steps_this_session = 0;
  double session_wall_seconds = 0;
  std::int64_t neighbor_list_builds = 0;  // whole run, all sessions
};

// `optional`: the optional fields of the schema this run sets ("logged", "operations").
nlohmann::json run_summary(const ParamSet& params, Simulation& sim, const Protocol& protocol,
                           const RunPerformance& perf,
                           const nlohmann::json& optional = nlohmann::json::object());

}  // namespace shields
