#pragma once
// Golden outputs of the engine (issue 11, part 3): forces, φ, energies and grain moments of fixed
// configurations, and final states of short fixed-Θ runs of the full model (≤ 2 τ_s, where the
// chaotic dynamics still amplify a round-off difference only to ~1e-11).
//
// The files under tests/golden/data/ hold each case's values as hexadecimal floats (exact bits).
// test_golden recomputes every case and compares (bitwise unless the case states a tolerance);
// make_golden rewrites them on purpose:
//   build/bin/make_golden tests/golden/data            (keeps the stored input bed)
//   build/bin/make_golden tests/golden/data --new-bed  (also settles and stores a new input bed)
//   build/bin/make_golden tests/golden/data --missing  (writes only the cases without a file)
// The input bed (dense_bed.txt) is made by the engine but read back as data, so the force cases
// test the force evaluation of the stored positions only.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "../support/support.hpp"

namespace shields::golden {

// Named fields of values, in a fixed order.
using Table = std::map<std::string, std::vector<double>>;

inline std::string format_table(const Table& t) {
  std::string out;
  char buf[64];
  for (const auto& [name, v] : t) {
    out += name + " " + std::to_string(v.size()) + "\n";
    for (double x : v) {
      std::snprintf(buf, sizeof buf, "%a\n", x);
      out += buf;
    }
  }
  return out;
}

inline Table parse_table(const std::string& text) {
  Table t;
  std::istringstream in(text);
  std::string name;
  std::size_t count;
  while (in >> name >> count) {
    std::vector<double>& v = t[name];
    v.resize(count);
    std::string word;
    for (std::size_t k = 0; k < count; ++k) {
      if (!(in >> word)) throw std::runtime_error("golden file: truncated field " + name);
      v[k] = std::strtod(word.c_str(), nullptr);
    }
  }
  return t;
}

inline Table read_table(const std::filesystem::path& p) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error("cannot read golden file " + p.string());
  std::ostringstream os;
  os << in.rdbuf();
  return parse_table(os.str());
}

// ---- configurations ------------------------------------------------------------------------

inline Model bed_model(std::initializer_list<std::string> extra = {}) {
  ParamSet p = test::params_with({"system.n=400", "system.width=30"});
  for (const auto& a : extra) p.set_from_assignment(a);
  return Model::from_params(p);
}

// The dense input bed: 400 grains of both species settled for 40 τ_s at Θ = 0.
inline State settle_bed() {
  const Model m = bed_model({"model.theta=0"});
  Simulation sim(m, random_placement(m));
  const auto steps = std::llround(40.0 / m.dt);
  for (long k = 0; k < steps; ++k) sim.step();
  return sim.state().sorted_by_id();
}

inline Table state_table(const State& s) {
  Table t;
  t["x"] = s.x;
  t["y"] = s.y;
  t["vx"] = s.vx;
  t["vy"] = s.vy;
  t["species"].assign(s.species.begin(), s.species.end());
  t["width"] = {s.width};
  return t;
}

inline State table_state(const Table& t) {
  State s;
  s.width = t.at("width")[0];
  s.resize(t.at("x").size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.x[i] = t.at("x")[i];
    s.y[i] = t.at("y")[i];
    s.vx[i] = t.at("vx")[i];
    s.vy[i] = t.at("vy")[i];
    s.species[i] = static_cast<std::uint8_t>(t.at("species")[i]);
    s.id[i] = static_cast<std::int64_t>(i);
  }
  return s;
}

// Pairs over the whole range of centre distances of the lens tables (and of contact), one pair
// per column, the columns far enough apart not to interact: for each species pair (small-small,
// small-large, large-large) distances from 0.01 to past D_ij + D_l, at varied angles.
inline State pair_sweep(double size_ratio) {
  const int per_kind = 240;
  const double col = 10.0;
  State s;
  s.width = col * 3 * per_kind;
  const int kinds[3][2] = {{0, 0}, {0, 1}, {1, 1}};
  for (int k = 0; k < 3; ++k) {
    const double di = kinds[k][0] ? size_ratio : 1.0, dj = kinds[k][1] ? size_ratio : 1.0;
    const double dmax = 0.5 * (di + dj) + size_ratio + 0.2;
    for (int q = 0; q < per_kind; ++q) {
      const double d = 0.01 + (dmax - 0.01) * q / (per_kind - 1);
      const double a = 0.7 * q;  // angles spread over the circle
      const double x0 = col * (k * per_kind + q) + 2.0, y0 = 6.0;
      const std::size_t i = s.size();
      s.resize(i + 2);
      s.x[i] = x0;
      s.y[i] = y0;
      s.x[i + 1] = x0 + d * std::cos(a);
      s.y[i + 1] = y0 + d * std::sin(a);
      s.species[i] = static_cast<std::uint8_t>(kinds[k][0]);
      s.species[i + 1] = static_cast<std::uint8_t>(kinds[k][1]);
      for (std::size_t g = i; g < i + 2; ++g) s.vx[g] = s.vy[g] = 0, s.id[g] = static_cast<std::int64_t>(g);
    }
  }
  return s;
}

// Grains at the wall: both species at heights from 0.02 to past D/2, alone, plus touching pairs at
// the wall (grain-grain and grain-wall contacts at once), with horizontal velocities (the wall
// rule sets them to zero).
inline State wall_grains(double size_ratio) {
  State s;
  s.width = 400.0;
  double x = 2.0;
  auto add = [&](double gx, double gy, int sp, double vx) {
    const std::size_t i = s.size();
    s.resize(i + 1);
    s.x[i] = gx;
    s.y[i] = gy;
    s.vx[i] = vx;
    s.vy[i] = -0.1;
    s.species[i] = static_cast<std::uint8_t>(sp);
    s.id[i] = static_cast<std::int64_t>(i);
  };
  for (int sp = 0; sp < 2; ++sp) {
    const double d = sp ? size_ratio : 1.0;
    for (int q = 0; q < 20; ++q, x += 6.0) add(x, 0.02 + 0.6 * d * q / 19.0, sp, 0.3);
  }
  for (int q = 0; q < 10; ++q, x += 9.0) {
    add(x, 0.3 + 0.02 * q, q % 2, 0.2);
    add(x + 0.9 + 0.03 * q, 0.45 + 0.01 * q, (q / 2) % 2, -0.2);
    add(x + 0.4, 1.2, 1, 0.0);
  }
  return s;
}

// ---- evaluations ---------------------------------------------------------------------------

// Per-grain vectors of the simulation, put back in id order.
inline void put_by_id(Table& t, const std::string& name, const Simulation& sim,
                      const std::vector<double>& v) {
  std::vector<double>& out = t[name];
  out.assign(v.size(), 0.0);
  for (std::size_t k = 0; k < v.size(); ++k) out[static_cast<std::size_t>(sim.state().id[k])] = v[k];
}

// The fields of the optional laws, only where the model has them (the cases without them keep
// the fields they were stored with): friction's torques, spins and tangential and rotational
// energies; the coupled fluid's column u at its faces and φ in its cells.
inline void add_law_fields(Table& t, const Model& m, const Simulation& sim) {
  if (m.frictional()) {
    put_by_id(t, "torque", sim, sim.torque());
    put_by_id(t, "omega", sim, sim.state().omega);
    t["friction_energies"] = {sim.tangential_energy(), sim.observables().rotational_energy};
  }
  if (const FluidColumn* c = sim.fluid_column()) {
    t["column_u"] = c->face_velocity();
    t["column_phi"] = c->cell_solid_fraction();
  }
}

// Whether evaluate and run use the reference back end (engine/backend.hpp): the golden cases
// computed over every pair instead of the neighbour list (test_golden.cpp).
inline bool& on_reference_backend() {
  static bool on = false;
  return on;
}

inline void choose_backend(Simulation& sim, int threads) {
  if (on_reference_backend()) sim.use_reference_backend();
  else if (threads > 1) sim.set_threads(threads);
}

// Forces, φ, u, |a|², energies, grain moments and contacts of `s` under `m` (threads T).
inline Table evaluate(const Model& m, const State& s, int threads = 1) {
  Simulation sim(m, s);
  choose_backend(sim, threads);
  Table t;
  put_by_id(t, "fx", sim, sim.force_x());
  put_by_id(t, "fy", sim, sim.force_y());
  put_by_id(t, "phi", sim, sim.phi());
  put_by_id(t, "fluid_u", sim, sim.fluid_velocity());
  put_by_id(t, "accel2", sim, sim.accel2());
  const auto moments = sim.grain_moments();
  for (int c = 0; c < 4; ++c) {
    std::vector<double> mc(moments.size());
    for (std::size_t k = 0; k < mc.size(); ++k) mc[k] = moments[k][static_cast<std::size_t>(c)];
    put_by_id(t, "moment" + std::to_string(c), sim, mc);
  }
  t["potential_energy"] = {sim.potential_energy()};
  const StepObservables& o = sim.observables();
  t["observables"] = {o.a_max, o.mean_vx, o.max_speed, o.kinetic_energy,
                      static_cast<double>(o.contacts), static_cast<double>(sim.threads())};
  add_law_fields(t, m, sim);
  return t;
}

// Final state and observables after `tau` τ_s at fixed Θ from `s`.
inline Table run(const Model& m, const State& s, double tau, int threads = 1) {
  Simulation sim(m, s);
  choose_backend(sim, threads);
  const auto steps = std::llround(tau / m.dt);
  for (long k = 0; k < steps; ++k) sim.step();
  Table t = state_table(sim.state().sorted_by_id());
  put_by_id(t, "phi", sim, sim.phi());
  put_by_id(t, "fx", sim, sim.force_x());
  t["potential_energy"] = {sim.potential_energy()};
  const StepObservables& o = sim.observables();
  t["observables"] = {o.a_max, o.mean_vx, o.max_speed, o.kinetic_energy,
                      static_cast<double>(o.contacts), static_cast<double>(steps),
                      static_cast<double>(sim.neighbor_list().builds()),
                      static_cast<double>(sim.threads())};
  add_law_fields(t, m, sim);
  return t;
}

// What a case computes: forces, φ and moments of a fixed configuration (evaluate), or the final
// state of a short run (run).
enum class Kind { Forces, Run };

// One golden case: its model's parameters (the registry coverage of test_golden_coverage.cpp reads
// the laws and choices they select) and what it computes from that model and the stored bed.
struct Case {
  std::string name;
  Kind kind;
  ParamSet params;
  std::function<Table(const Model& m, const State& bed)> make;
  Table compute(const State& bed) const { return make(Model::from_params(params), bed); }
};

// Every golden case; `bed` is the stored dense input bed.
inline std::vector<Case> cases() {
  const double ratio = bed_model().size_ratio;
  std::vector<Case> c;
  // The 400-grain bed's parameters with `extra`.
  auto bed_params = [](std::vector<std::string> extra) {
    ParamSet p = test::params_with({"system.n=400", "system.width=30"});
    for (const auto& a : extra) p.set_from_assignment(a);
    return p;
  };
  using Input = std::function<State(const Model& m, const State& bed)>;
  const Input the_bed = [](const Model&, const State& bed) { return bed; };
  const Input tiled_bed = [](const Model&, const State& bed) { return tile_side_by_side(bed, 10); };
  const Input pairs = [ratio](const Model&, const State&) { return pair_sweep(ratio); };
  const Input walls = [ratio](const Model&, const State&) { return wall_grains(ratio); };
  auto forces = [&c](std::string name, ParamSet p, Input in, int threads = 1) {
    c.push_back({std::move(name), Kind::Forces, std::move(p),
                 [in, threads](const Model& m, const State& bed) {
                   return evaluate(m, in(m, bed), threads);
                 }});
  };
  // A run of `tau` τ_s (tau < 0: -tau steps).
  auto run_for = [&c](std::string name, ParamSet p, Input in, double tau, int threads = 1) {
    c.push_back({std::move(name), Kind::Run, std::move(p),
                 [in, tau, threads](const Model& m, const State& bed) {
                   return run(m, in(m, bed), tau < 0 ? -tau * m.dt : tau, threads);
                 }});
  };
  forces("forces_bed", bed_params({}), the_bed);
  forces("forces_bed_exclude", bed_params({"model.phi_wall=exclude"}), the_bed);
  forces("forces_bed_contact_only", bed_params({"model.b=0"}), the_bed);
  forces("forces_bed_mean_reference", bed_params({"model.reference_diameter=mean"}), the_bed);
  forces("forces_bed_exact_lens", bed_params({"model.lens=exact"}), the_bed);
  forces("forces_bed_tiled_threads3", test::params_with({"system.n=4000", "system.width=300"}),
         tiled_bed, 3);
  forces("forces_pairs", bed_params({"system.n=1440", "system.width=7200"}), pairs);
  forces("forces_pairs_exact_lens",
         bed_params({"system.n=1440", "system.width=7200", "model.lens=exact"}), pairs);
  forces("forces_wall", bed_params({"system.n=70", "system.width=400"}), walls);
  forces("forces_wall_exclude",
         bed_params({"system.n=70", "system.width=400", "model.phi_wall=exclude"}), walls);
  run_for("run_wall_3steps", bed_params({"system.n=70", "system.width=400", "model.theta=0.5"}),
          walls, -3);
  run_for("run_bed_theta0.6_2tau", bed_params({"model.theta=0.6"}), the_bed, 2.0);
  run_for("run_bed_exclude_1tau", bed_params({"model.theta=0.6", "model.phi_wall=exclude"}),
          the_bed, 1.0);
  run_for("run_bed_contact_only_1tau", bed_params({"model.theta=0.6", "model.b=0"}), the_bed, 1.0);
  run_for("run_bed_mean_reference_1tau",
          bed_params({"model.theta=0.4", "model.gamma=0.5", "model.reference_diameter=mean"}),
          the_bed, 1.0);
  run_for("run_bed_exact_lens_1tau", bed_params({"model.theta=0.6", "model.lens=exact"}), the_bed,
          1.0);
  run_for("run_fall_2tau", test::params_with({"model.theta=0.3"}),
          [](const Model& m, const State&) { return random_placement(m); }, 2.0);
  // Every registered law beyond the seed's model (friction with both wall rules, the smooth-step
  // and coupled fluid profiles, the coupled fluid's Van Driest damping, the Dallavalle drag, the
  // cohesion pair law, the turbulent fluctuations): forces, energies and moments of the bed, and a short run, so that the laws
  // stay bit for bit when the engine is restructured. test_golden_coverage.cpp fails when a
  // registered law or a choice of the physics sections lacks a forces case or a run case here.
  for (const auto& [name, extra] : std::vector<std::pair<std::string, std::vector<std::string>>>{
           {"friction", {"model.friction=0.5"}},
           {"friction_coulomb_wall", {"model.friction=0.5", "model.wall_friction=coulomb"}},
           {"smooth_step", {"model.fluid_profile=smooth_step"}},
           {"mixing_length", {"model.fluid_profile=mixing_length"}},
           {"van_driest", {"model.fluid_profile=mixing_length", "fluid.mixing_length=van_driest"}},
           {"dallavalle", {"model.drag_law=dallavalle"}},
           {"cohesion", {"model.cohesion=0.5", "model.cohesion_range=0.2"}},
           {"turbulence", {"turbulence.fluctuations=random_walk", "turbulence.intensity=0.3",
                           "turbulence.eddy_lifetime=0.2"}}}) {
    forces("forces_bed_" + name, bed_params(extra), the_bed);
    std::vector<std::string> running = extra;
    running.insert(running.begin(), "model.theta=0.6");
    run_for("run_bed_" + name + "_1tau", bed_params(running), the_bed, 1.0);
  }
  run_for("run_tiled_threads2_0.5tau",
          test::params_with({"system.n=4000", "system.width=300", "model.theta=0.6"}), tiled_bed,
          0.5, 2);
  return c;
}

}  // namespace shields::golden
