// What changes a run beyond its configuration (docs/python.md, "Operations that act"): the
// updaters' state changes, the custom force, and the quantities of one's own logged with it; what
// a run records of them (config.toml, the checkpoint's "operations" section, summary.json).
#include <algorithm>
#include <cmath>
#include <numeric>
#include <utility>

#include <fmt/format.h>

#include "shields/engine/state_check.hpp"
#include "shields/base/error.hpp"
#include "shields/model/options.hpp"
#include "shields/model/protocol_table.hpp"
#include "shields/run/run_loop.hpp"

namespace shields {

namespace {

// Row k of an id-order array is grain internal[k] of the engine (its ids ascending).
std::vector<std::size_t> id_rows(const State& s) {
  std::vector<std::size_t> order(s.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return s.id[a] < s.id[b]; });
  return order;
}

// Values given in id order written into `to` (internal order); refused unless one per grain,
// every one finite.
void take(const std::vector<double>& from, std::vector<double>& to,
          const std::vector<std::size_t>& rows, const char* what, const State& s) {
  if (from.empty()) return;
  if (from.size() != rows.size())
    throw OptionError(fmt::format("{}: {} values for {} grains (one per grain, rows in "
                                  "grain-id order)",
                                  what, from.size(), rows.size()));
  for (std::size_t k = 0; k < rows.size(); ++k) {
    if (!std::isfinite(from[k]))
      throw OptionError(fmt::format("{} of grain id {} is {}: not a finite number", what,
                                    s.id[rows[k]], from[k]));
    to[rows[k]] = from[k];
  }
}

std::string joined(const std::vector<std::string>& names, const char* sep) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : sep) + n;
  return out;
}

}  // namespace

void RunLoop::change_state(const StateChange& c) {
  const Model& m = sim_.model();
  if (c.theta) {
    const ProtocolEntry* e = find_protocol(protocol_->name());
    if (!(e && e->takes_a_schedule))
      throw OptionError(fmt::format("updater: theta: protocol {} sets Θ itself; an updater may set "
                                    "Θ with run.protocol = \"fixed\" or \"schedule\"",
                                    protocol_->name()));
    check_non_negative(*c.theta, {"updater: theta", ""});
    try {
      m.check_theta(*c.theta, "updater: theta");
    } catch (const Error& e) {
      throw OptionError(e.what());
    }
  }
  const bool moves = !c.x.empty() || !c.y.empty();
  const bool kicks = !c.vx.empty() || !c.vy.empty() || !c.omega.empty();
  if (!c.omega.empty() && !m.frictional())
    throw OptionError("updater: omega: the grains of a frictionless run (model.friction = 0) do "
                      "not spin");
  State s = sim_.state();
  const auto rows = id_rows(s);
  take(c.x, s.x, rows, "updater: x", s);
  take(c.y, s.y, rows, "updater: y", s);
  take(c.vx, s.vx, rows, "updater: vx", s);
  take(c.vy, s.vy, rows, "updater: vy", s);
  take(c.omega, s.omega, rows, "updater: omega", s);
  for (auto& x : s.x) x -= s.width * std::floor(x / s.width);
  if (moves)  // inside the box: above the wall, not into another grain (engine/state_check.hpp)
    try {
      check_state(s, m.size_ratio, {0.1, 0.1});
    } catch (const Error& e) {
      throw OptionError(std::string("updater: positions: ") + e.what());
    }
  for (std::size_t i = 0; i < s.size(); ++i) {  // what a checkpoint's grains may do in a step
    const double speed = std::hypot(s.vx[i], s.vy[i]);
    const double r = 0.5 * m.species[s.species[i]].diameter;
    if (!(speed * m.dt <= Model::max_grain_step) ||
        !(std::abs(s.omega[i]) * r * m.dt <= Model::max_grain_step))
      throw OptionError(fmt::format("updater: grain id {} would move {:.3g} D_s (speed {:.6g}, "
                                    "spin {:.6g}) in one step, more than the {} a run resolves",
                                    s.id[i], std::max(speed, std::abs(s.omega[i]) * r) * m.dt,
                                    speed, s.omega[i], Model::max_grain_step));
  }
  if (moves || kicks) {
    // The bed continues as a checkpoint of the changed state would: the same list where the
    // grains stay (moved grains are sorted and listed afresh: the list build needs the cell
    // order of the positions it is built at), the springs, φ cache, fluid column, eddies and
    // custom force kept.
    Model model = m;
    model.set_theta(sim_.theta());
    Simulation fresh = moves ? Simulation(model, std::move(s), sim_.step_count(),
                                          sim_.keyed_history())
                             : Simulation(model, std::move(s), sim_.neighbor_list().x_ref(),
                                          sim_.neighbor_list().y_ref(), sim_.step_count(),
                                          sim_.keyed_history());
    fresh.set_threads(sim_.requested_threads());
    fresh.take_eddies_of(sim_);
    if (const LazyPhi* cache = sim_.phi_cache(); cache && !moves)
      fresh.restore_phi_cache(sim_.cached_phi(), cache->bounds(), cache->full_steps_left(),
                              cache->backoff());
    if (const FluidColumn* f = sim_.fluid_column())
      fresh.restore_fluid(f->face_velocity(), f->cell_solid_fraction(), f->face_drag(),
                          f->applied_stress());
    if (!sim_.custom_force_x().empty()) {  // by grain id: a move re-sorts the grains
      const auto rows = rows_of_same_grains(sim_.state(), fresh.state());
      std::vector<double> fx(rows.size()), fy(rows.size());
      for (std::size_t k = 0; k < rows.size(); ++k) {
        fx[k] = sim_.custom_force_x()[rows[k]];
        fy[k] = sim_.custom_force_y()[rows[k]];
      }
      fresh.set_custom_force(std::move(fx), std::move(fy));
    }
    builds_before_ += sim_.neighbor_list().builds() - (moves ? 0 : fresh.neighbor_list().builds());
    std::swap(sim_, fresh);
    if (opt_.replaced) opt_.replaced(std::move(fresh));
  }
  if (c.theta) sim_.set_theta(*c.theta);
  if (moves || kicks || c.theta) bed_.rest_window().restart(sim_);  // a new block from the change
  ++state_changes_;
}

// The updaters due after this step (not after the last: the run has ended); false when one asks
// to stop.
bool RunLoop::run_updaters() {
  if (protocol_->ended()) return true;
  bool go_on = true;
  const std::int64_t step = sim_.step_count();
  for (const auto& u : opt_.updaters)
    if (step % u.every == 0) go_on = u.call(*this) && go_on;
  return go_on;
}

void RunLoop::refresh_custom_force() {
  auto [fx, fy] = opt_.custom_force->refresh(sim_);
  if (fx.empty() && fy.empty()) return;  // kept as it is (the callable failed: the run stops)
  const State& s = sim_.state();
  std::vector<double> ix(s.size()), iy(s.size());
  const auto rows = id_rows(s);
  take(fx, ix, rows, "custom force x", s);
  take(fy, iy, rows, "custom force y", s);
  if (fx.empty() || fy.empty())
    throw OptionError("custom_force: give (n, 2) values, fx and fy of every grain");
  sim_.set_custom_force(std::move(ix), std::move(iy));
}

std::string RunLoop::config_text() const {
  std::string text = params_.to_toml();
  if (!records_operations()) return text;  // the configuration alone, as always
  std::vector<std::string> what;
  for (const auto& u : opt_.updaters) what.push_back(fmt::format("an updater every {} steps", u.every));
  if (opt_.custom_force)
    what.push_back(opt_.custom_force->array
                       ? std::string("a custom force (a constant array)")
                       : fmt::format("a custom force (a callable, refreshed every {} steps)",
                                     opt_.custom_force->every));
  std::vector<std::string> names;
  for (const auto& q : opt_.logged) names.push_back(q.name);
  text += "\n# Python operations of this run (docs/python.md, \"Operations that act\"):\n";
  if (!what.empty())
    text += "#   changed by " + joined(what, ", ") +
            ": its files are not those of this configuration alone\n";
  if (!names.empty())
    text += "#   logged with it: " + joined(names, ", ") + " (columns of timeseries.csv)\n";
  text += "# It resumes only with the same given again (shields.resume).\n";
  return text;
}

void RunLoop::save_operations(io::Checkpoint& c) const {
  c.section("run").put_string("config_toml", config_text());  // as config.toml says
  if (!records_operations()) return;
  io::CheckpointSection& s = c.section("operations");
  std::vector<std::int64_t> every;
  for (const auto& u : opt_.updaters) every.push_back(u.every);
  s.put_vector("updater_every", every);
  std::vector<std::string> names;
  for (const auto& q : opt_.logged) names.push_back(q.name);
  s.put_string("logged", joined(names, "\n"));
  s.put<std::int64_t>("force_every", opt_.custom_force ? opt_.custom_force->every : -1);
  s.put<std::int64_t>("force_array", opt_.custom_force && opt_.custom_force->array);
  s.put("state_changes", state_changes_);
  if (opt_.custom_force) {  // in id order
    const auto rows = id_rows(sim_.state());
    std::vector<double> fx(rows.size()), fy(rows.size());
    for (std::size_t k = 0; k < rows.size(); ++k)
      fx[k] = sim_.custom_force_x()[rows[k]], fy[k] = sim_.custom_force_y()[rows[k]];
    s.put_vector("force_x", fx);
    s.put_vector("force_y", fy);
  }
}

void RunLoop::restore_operations(const io::Checkpoint& c) {
  const bool had = c.has_section("operations");
  std::vector<std::int64_t> every, given;
  std::string logged, given_logged;
  std::int64_t force_every = -1, force_array = 0;
  if (had) {
    const io::CheckpointSection& s = c.section("operations");
    every = s.get_vector<std::int64_t>("updater_every");
    logged = s.get_string("logged");
    force_every = s.get<std::int64_t>("force_every");
    force_array = s.get<std::int64_t>("force_array");
    state_changes_ = s.get<std::int64_t>("state_changes");
  }
  for (const auto& u : opt_.updaters) given.push_back(u.every);
  std::vector<std::string> names;
  for (const auto& q : opt_.logged) names.push_back(q.name);
  given_logged = joined(names, "\n");
  const std::int64_t given_every = opt_.custom_force ? opt_.custom_force->every : -1;
  const std::int64_t given_array = opt_.custom_force && opt_.custom_force->array;
  if (every != given || logged != given_logged || force_every != given_every ||
      force_array != given_array) {
    auto describe = [](const std::vector<std::int64_t>& e, const std::string& l, std::int64_t fe,
                       std::int64_t fa) {
      std::string u;
      for (auto k : e) u += fmt::format("{}{}", u.empty() ? "" : ", ", k);
      std::string lg = l;
      std::replace(lg.begin(), lg.end(), '\n', ' ');
      return fmt::format("updaters every [{}] steps, custom force {}, logged [{}]", u,
                         fe < 0 ? "none" : fa ? "array" : fmt::format("callable every {}", fe),
                         lg);
    };
    throw Error(fmt::format("cannot resume '{}': the run was started with {} (its config.toml "
                            "says so), and this resume gives {}: a run changed or logged by "
                            "Python operations resumes only with the same given again "
                            "(shields.resume(DIR, updaters=..., custom_force=..., log=...))",
                            opt_.out.string(), describe(every, logged, force_every, force_array),
                            describe(given, given_logged, given_every, given_array)));
  }
  if (!opt_.custom_force) return;
  const io::CheckpointSection& s = c.section("operations");
  const std::vector<double> fx = s.get_vector<double>("force_x"), fy = s.get_vector<double>("force_y");
  if (opt_.custom_force->array && opt_.custom_force->refresh(sim_) != std::make_pair(fx, fy))
    throw Error(fmt::format("cannot resume '{}': the custom force array given is not the one "
                            "the run was started with",
                            opt_.out.string()));
  const State& st = sim_.state();
  const auto rows = id_rows(st);
  std::vector<double> ix(st.size()), iy(st.size());
  take(fx, ix, rows, "checkpointed custom force x", st);
  take(fy, iy, rows, "checkpointed custom force y", st);
  sim_.set_custom_force(std::move(ix), std::move(iy));
}

nlohmann::json RunLoop::summary_operations() const {
  nlohmann::json out = nlohmann::json::object();
  if (const auto values = outputs_.logged_values(); !values.empty()) {
    nlohmann::json logged = nlohmann::json::object();
    for (const LoggedValue& q : values)
      logged[q.name] = q.count && std::isfinite(q.value)
                           ? nlohmann::json(static_cast<std::int64_t>(q.value))
                           : nlohmann::json(q.value);
    out["logged"] = logged;
  }
  if (!acted_on()) return out;
  nlohmann::json ops = nlohmann::json::object();
  nlohmann::json every = nlohmann::json::array();
  for (const auto& u : opt_.updaters) every.push_back(u.every);
  ops["updaters"] = every;
  ops["state_changes"] = state_changes_;
  if (opt_.custom_force)
    ops["custom_force"] = opt_.custom_force->array
                              ? nlohmann::json{{"kind", "array"}}
                              : nlohmann::json{{"kind", "callable"},
                                               {"every", opt_.custom_force->every}};
  else
    ops["custom_force"] = nullptr;
  out["operations"] = ops;
  return out;
}

}  // namespace shields
