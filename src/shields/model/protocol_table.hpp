#pragma once
// The protocols, one row each: the name run.protocol takes, what the protocol does, how its runs
// end (summary.json "status"), and whether it continues a bed. The model layer holds the table
// (what each protocol is); the protocols layer holds their classes and factories
// (protocols/registry.hpp pairs one factory with each row, checked at compile time).
//
// Everything that lists the protocols or their statuses reads this table: the choices and the
// documentation of run.protocol (model/param_rows.cpp, so `shields params`, docs/parameters.md and the
// refusal of an unknown name), the meaning of summary.json's "protocol" and "status"
// (model/result_schema.hpp, so `shields schema`, docs/formats.md), the statuses a sweep chain's
// `when` may name (sweep/plan.cpp), `shields run --help`, make_protocol (protocols/protocol.hpp),
// and Protocol::end, which refuses a status its row does not list.
#include <algorithm>
#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace shields {

struct ProtocolEntry {
  const char* name;      // a choice of run.protocol
  const char* summary;   // what a run of it does, for the parameter's documentation
  const char* statuses;  // how its runs end, ", "-separated: the values of summary.json "status"
  // Whether it continues a bed: it needs run.start_from and starts at run.theta_start, or (0) at
  // the Θ the start state was made at (protocols/run_setup.cpp).
  bool continues_a_bed;
  // Whether a Θ schedule function (RunOptions::theta_schedule, the Python `schedule`) may drive
  // it: false for the protocols that set or hold Θ themselves (A holds it, B ramps it).
  bool takes_a_schedule;
};

inline constexpr std::array protocol_registry{
    ProtocolEntry{"fixed", "constant Θ for t_max", "completed", false, true},
    ProtocolEntry{"A", "mobile to rest", "stopped, mobile", false, false},
    ProtocolEntry{"B", "ramp Θ until failure", "failed, theta_max, t_max", true, false},
    ProtocolEntry{"schedule", "Θ(t) from run.theta_schedule for t_max", "completed", false, true},
};

// The row named `name`, or nullptr.
inline const ProtocolEntry* find_protocol(const std::string& name) {
  for (const auto& e : protocol_registry)
    if (name == e.name) return &e;
  return nullptr;
}

// The names, in registry order.
inline std::vector<std::string> protocol_names() {
  std::vector<std::string> names;
  for (const auto& e : protocol_registry) names.emplace_back(e.name);
  return names;
}

// The statuses of one row.
inline std::vector<std::string> statuses_of(const ProtocolEntry& e) {
  std::vector<std::string> out;
  for (std::string_view rest = e.statuses; !rest.empty();) {
    const std::size_t comma = rest.find(", ");
    out.emplace_back(rest.substr(0, comma));
    rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 2);
  }
  return out;
}

// Every status of every protocol, in registry order, each once: the values of summary.json
// "status" and of a sweep chain's `when`.
inline std::vector<std::string> run_statuses() {
  std::vector<std::string> out;
  for (const auto& e : protocol_registry)
    for (auto& s : statuses_of(e))
      if (std::find(out.begin(), out.end(), s) == out.end()) out.push_back(std::move(s));
  return out;
}

// "fixed, A or B".
inline std::string protocol_name_list() {
  std::string out;
  for (std::size_t k = 0; k < protocol_registry.size(); ++k) {
    if (k > 0) out += k + 1 == protocol_registry.size() ? " or " : ", ";
    out += protocol_registry[k].name;
  }
  return out;
}

}  // namespace shields
