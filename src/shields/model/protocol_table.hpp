#pragma once
// The protocols, one row each: the name run.protocol takes, what the protocol does, how its runs
// end (summary.json "status"), whether it continues a bed or takes a Θ schedule, its own
// parameter rows (the table's [run] section lists them after the common rows, in this order), its
// own results in summary.json, and what the analysis reads of it (its role, and which statuses
// mean rest, mobile and failure). The model layer holds the table
// (what each protocol is); the protocols layer holds their classes and factories
// (run/registry.hpp pairs one factory with each row, checked at compile time).
//
// Everything that lists the protocols or their statuses reads this table: the choices and the
// documentation of run.protocol (model/param_rows.cpp, so `shields params`, docs/parameters.md and the
// refusal of an unknown name), the meaning of summary.json's "protocol" and "status"
// (model/result_schema.hpp, so `shields schema`, docs/formats.md), the statuses a sweep chain's
// `when` may name (sweep/plan.cpp), `shields run --help`, make_protocol (run/protocol.hpp),
// and Protocol::end, which refuses a status its row does not list.
#include <algorithm>
#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "shields/model/param_builders.hpp"
#include "shields/model/result_field.hpp"

namespace shields {

// The parameter rows of the protocols that have their own (ProtocolEntry::parameters).
namespace protocol_rows {
using namespace param_rows;

// Protocol B (docs/protocols.md §7): the ramp, the holds and the mobile criterion.
inline void ramp_rows(std::vector<ParamSpec>& t) {
  t.push_back(measured(real("run", "theta_start", 0.0, "1", 0, inf, false,
                   "protocol B: Θ at the start of the ramp; 0 uses the Θ of the start state",
                   "docs/protocols.md §7.1"), "B"));
  t.push_back(measured(real("run", "check_window", 1.0, "t_c", 0, inf, true,
                   "protocol B: length of one check window", "docs/protocols.md §7.2"), "B"));
  t.push_back(measured(real("run", "ramp_fraction", 0.01, "1", 0, inf, true,
                   "protocol B: Θ ← Θ (1 + ramp_fraction) after each quiet window",
                   "docs/protocols.md §7.2"), "B"));
  t.push_back(measured(real("run", "t_hold_max", 0.0, "tau_s", 0, inf, false,
                   "protocol B: an early verdict for quick looks, off at 0: a hold that stays "
                   "mobile this long after turning mobile (mean v̄_g over the second half above "
                   "mobile_speed) is permanent before the horizon t_max; biased toward low Θ_f "
                   "and short t_m (docs/protocols.md)",
                   "docs/protocols.md"), "B"));
  t.push_back(measured(real("run", "theta_max", 2.0, "1", 0, inf, true,
                   "protocol B: stop without failure when Θ reaches this value", "docs/protocols.md §7.6"), "B"));
  t.push_back(measured(real("run", "mobile_accel_ratio", 10.0, "1", 0, inf, true,
                   "protocol B: a held bed is mobile when a_max / a_thresh exceeds this (and "
                   "v̄_g exceeds mobile_speed)",
                   "docs/protocols.md §7.3"), "B"));
  t.push_back(measured(real("run", "mobile_speed", 0.04, "V_s", 0, inf, true,
                   "protocol B: a held bed is mobile when v̄_g exceeds this (and a_max / "
                   "a_thresh exceeds mobile_accel_ratio)",
                   "docs/protocols.md §7.3"), "B"));
  t.push_back(measured(choice("run", "mobile_measure", "mean_speed",
                     {"mean_speed", "grain_flux", "local_flux"},
                     "protocol B: what the mobile criterion measures: mean_speed, v̄_g over all N "
                     "grains against mobile_speed (one grain at speed v adds v/N: the threshold "
                     "depends on N), grain_flux, q = v̄_g N D_s / W per unit bed width against "
                     "mobile_flux (one grain adds v D_s / W: independent of the bed's depth), or "
                     "local_flux, the largest q over windows of width mobile_window against "
                     "mobile_flux (a failure anywhere along a wide bed counts)",
                     "docs/protocols.md"), "B"));
  t.push_back(measured(real("run", "mobile_flux", 0.32, "V_s", 0, inf, true,
                   "protocol B with mobile_measure = grain_flux (or local_flux): a held bed is "
                   "mobile when q = v̄_g N D_s / W (or the largest window's q) exceeds this (0.32 is mobile_speed's 0.04 at the fill "
                   "height N D_s / W = 8 of the plans)",
                   "docs/protocols.md"), "B"));
  t.push_back(measured(real("run", "mobile_window", 12.5, "D_s", 0, inf, true,
                   "protocol B with mobile_measure = local_flux: the bed's width is cut into "
                   "floor(W / mobile_window) equal windows (one where W < 2 mobile_window), and "
                   "the measure is the largest window's grain flux per unit width",
                   "docs/protocols.md"), "B"));
  t.push_back(measured(real("run", "hold_sample_interval", 0.01, "tau_s", 0, inf, true,
                   "protocol B: interval between the samples of v̄_g during a hold (the "
                   "mobilisation time is read from them; rounded to whole steps, at least one)",
                   "docs/protocols.md §7.5"), "B"));
  t.push_back(measured(real("run", "mobilization_fraction", 0.9, "1", 0, 1, true,
                   "protocol B: the mobilisation time ends when v̄_g first reaches this fraction "
                   "of its late-time mean (over the second half of the permanent hold)",
                   "docs/protocols.md §7.5"), "B"));
}

// The schedule protocol: Θ(t) from a table.
inline void schedule_rows(std::vector<ParamSpec>& t) {
  t.push_back(real_list("run", "theta_schedule", "1", 0,
                        "protocol schedule: pairs t, Θ (t in tau_s, increasing): Θ from the first "
                        "step whose time reaches each t, constant in between",
                        "docs/protocols.md"));
}

// Their own fields of summary.json (ProtocolEntry::results; model/result_schema.hpp lists them
// after the common fields, each marked with its protocol).
inline void rest_results(std::vector<ResultField>& f) {
  f.push_back({"results.t_stop", "REAL", "tau_s", "", "t_stop",
               "first time the bed is at rest (null: mobile at t_max)"});
}
inline void ramp_results(std::vector<ResultField>& f) {
  f.push_back({"results.theta_failure", "REAL", "1", "", "theta_failure", "Θ of the permanent event"});
  f.push_back({"results.failure_depth", "REAL", "D_s", "", "failure_depth",
               "failure depth of the permanent event"});
  f.push_back({"results.mobilization_time", "REAL", "tau_s", "", "mobilization_time",
               "time from the permanent event's start to 90 % of its late-time v̄_g"});
  f.push_back({"results.early_verdict", "REAL", "tau_s", "", "",
               "run.t_hold_max where the early verdict was on (biased, docs/protocols.md, "
               "Permanence); null: permanence at the horizon run.t_max from each hold's start"});
  f.push_back({"results.events", "JSON", "-", "", "",
               "every event of the ramp: theta, start, end, kind, first_mobile, failure_depth "
               "(as events.csv)"});
}

}  // namespace protocol_rows

// What a protocol measures for the study's analysis (docs/analysis.md): cessation (a mobile bed
// at fixed Θ comes to rest or stays mobile: Θ_c, t_s), onset (a static bed under a rising Θ
// fails: Θ_f, t_m), or neither.
enum class StudyRole { None, Cessation, Onset };
// What a run's status means to the analysis.
enum class RunOutcome { Rest, Mobile, Failed, Other };

struct ProtocolEntry {
  const char* name;      // a choice of run.protocol
  const char* summary;   // what a run of it does, for the parameter's documentation
  const char* statuses;  // how its runs end, ", "-separated: the values of summary.json "status"
  // Whether it continues a bed: it needs run.start_from and starts at run.theta_start, or (0) at
  // the Θ the start state was made at (run/run_setup.cpp).
  bool continues_a_bed;
  // Whether a Θ schedule function (RunOptions::theta_schedule, the Python `schedule`) may drive
  // it: false for the protocols that set or hold Θ themselves (A holds it, B ramps it).
  bool takes_a_schedule;
  // Its own parameter rows, or null (the common rows of [run] serve it).
  void (*parameters)(std::vector<ParamSpec>&) = nullptr;
  // Its own results in summary.json, or null (the common fields serve it).
  void (*results)(std::vector<ResultField>&) = nullptr;
  // Its role in the analysis, and which of its statuses say the bed came to rest, stayed mobile
  // or failed (null: none of its statuses does).
  StudyRole role = StudyRole::None;
  const char* rest = nullptr;
  const char* mobile = nullptr;
  const char* failed = nullptr;
};

inline constexpr std::array protocol_registry{
    ProtocolEntry{"fixed", "constant Θ for t_max", "completed", false, true},
    ProtocolEntry{"A", "mobile to rest", "stopped, mobile", false, false, nullptr,
                  protocol_rows::rest_results, StudyRole::Cessation, "stopped", "mobile"},
    ProtocolEntry{"B", "ramp Θ until failure", "failed, theta_max, t_max", true, false,
                  protocol_rows::ramp_rows, protocol_rows::ramp_results, StudyRole::Onset, nullptr,
                  nullptr, "failed"},
    ProtocolEntry{"schedule", "Θ(t) from run.theta_schedule for t_max", "completed", false, true,
                  protocol_rows::schedule_rows},
};

// The row named `name`, or nullptr.
inline const ProtocolEntry* find_protocol(const std::string& name) {
  for (const auto& e : protocol_registry)
    if (name == e.name) return &e;
  return nullptr;
}

// The role of the protocol named `name` (None for an unknown name).
inline StudyRole role_of(const std::string& name) {
  const ProtocolEntry* e = find_protocol(name);
  return e ? e->role : StudyRole::None;
}

// What `status` of a run of protocol `name` means.
inline RunOutcome outcome_of(const std::string& name, const std::string& status) {
  const ProtocolEntry* e = find_protocol(name);
  if (!e) return RunOutcome::Other;
  if (e->rest && status == e->rest) return RunOutcome::Rest;
  if (e->mobile && status == e->mobile) return RunOutcome::Mobile;
  if (e->failed && status == e->failed) return RunOutcome::Failed;
  return RunOutcome::Other;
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
