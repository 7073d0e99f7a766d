// bench_step: a developer's micro-benchmark of Simulation::step() on one settled bed, for
// profiling and for best-of-k timing on a noisy machine (docs/performance.md).
//
//   bench_step [--case full_static|full_mobile|contact_only] [--copies C] [--steps S]
//              [--repeat R] [--threads T] [--cache DIR] [--start STATE.csv --theta T] [--motion]
//              [--phi-tolerance E] [--set KEY=VALUE ...]
//
// The bed is the one of `shields bench` (n = 800, width 50, Γ = 0.25, settled for t = 30 τ_s from
// the default random placement; --copies tiles it side by side as the scaling cases do). The
// settled state is cached in DIR (default /tmp) as raw doubles, so a profile measures the
// stepping only. Under valgrind (callgrind with --collect-atstart=no) only the timed steps are
// collected. Prints every repeat's particle-steps per second and the best and median.
// --start runs from a state CSV instead (its n and width; b = 4, Γ = 0.25, Θ from --theta), e.g.
// the developed mobile bed that `shields bench --case mobile_developed` caches
// ($SHIELDS_BENCH_CACHE, docs/performance.md), so that a profile sees a mobile bed's rebuilds.
// --set changes a parameter of the timed model (e.g. model.friction=0.5, the friction_static
// case of `shields bench`; model.fluid_profile=mixing_length, the coupled fluid) on the same
// settled bed (settled without them), so that callgrind counts every law's step.
// --motion times nothing: it follows every pair within the φ range (by grain ids) over the steps
// and prints the distribution of |d(t + dt) - d(t)| and, for a per-pair cache of the lens about
// a reference distance d0, the fraction of evaluations with |d - d0| beyond a window, d0 reset
// at each miss or fixed at each list build (docs/performance.md, "Measured and not used").
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <utility>
#include <vector>

#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#define SHIELDS_BENCH_CALLGRIND 1
#endif

#include "shields/engine/placement.hpp"
#include "shields/engine/simulation.hpp"
#include "shields/io/state_file.hpp"
#include "shields/model/model.hpp"
#include "shields/model/params.hpp"

using namespace shields;

namespace {

struct Options {
  std::string name = "full_static";
  int copies = 1;
  long steps = 2000;
  int repeat = 5;
  int threads = 1;
  std::string cache = "/tmp";
  std::string start;  // a state CSV to start from (--start)
  double theta = -1;  // Θ of a --start run
  bool motion = false;
  double phi_tolerance = 0;  // model.phi_tolerance (--phi-tolerance)
  std::vector<std::string> sets;  // KEY=VALUE of the timed model (--set)
};

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr,
               "bench_step: %s\nusage: bench_step [--case full_static|full_mobile|contact_only] "
               "[--copies C] [--steps S] [--repeat R] [--threads T] [--cache DIR] "
               "[--start STATE.csv --theta T] [--motion] [--phi-tolerance E] [--set KEY=VALUE]\n",
               why);
  std::exit(2);
}

Model make_model(const Options& o, int copies, std::size_t n = 800, double width = 50.0) {
  ParamSet p;
  double b = 4.0, theta = 0.3;
  if (!o.start.empty()) theta = o.theta;
  else if (o.name == "full_mobile") theta = 1.0;
  else if (o.name == "contact_only") b = 0.0;
  else if (o.name != "full_static") usage("unknown case");
  p.set("system.n", static_cast<std::int64_t>(n) * copies);
  p.set("system.width", width * copies);
  p.set("model.b", b);
  p.set("model.theta", theta);
  p.set("model.gamma", 0.25);
  p.set("model.phi_tolerance", o.phi_tolerance);
  for (const std::string& a : o.sets) p.set_from_assignment(a);
  return Model::from_params(p);
}

template <class T>
void put(std::ofstream& f, const std::vector<T>& v) {
  f.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
}
template <class T>
bool get(std::ifstream& f, std::vector<T>& v, std::size_t n) {
  v.resize(n);
  f.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
  return static_cast<bool>(f);
}

State settled_base(const Options& o) {
  const auto path = std::filesystem::path(o.cache) / ("shields_bench_step_" + o.name + ".bin");
  State s;
  std::ifstream in(path, std::ios::binary);
  std::uint64_t n = 0;
  if (in && in.read(reinterpret_cast<char*>(&n), sizeof n) && n == 800 &&
      in.read(reinterpret_cast<char*>(&s.width), sizeof s.width) && get(in, s.x, n) &&
      get(in, s.y, n) && get(in, s.vx, n) && get(in, s.vy, n) && get(in, s.species, n) &&
      get(in, s.id, n))
    return s;
  Options exact = o;  // the settled bed is the exact model's, whatever the tolerance timed
  exact.phi_tolerance = 0;
  exact.sets.clear();
  const Model m = make_model(exact, 1);
  std::fprintf(stderr, "bench_step: settling %s for t = 30 (cached in %s)\n", o.name.c_str(),
               path.c_str());
  Simulation sim(m, random_placement(m));
  const long settle = static_cast<long>(30.0 / m.dt + 0.5);
  for (long k = 0; k < settle; ++k) sim.step();
  s = sim.state();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  n = s.size();
  out.write(reinterpret_cast<const char*>(&n), sizeof n);
  out.write(reinterpret_cast<const char*>(&s.width), sizeof s.width);
  put(out, s.x), put(out, s.y), put(out, s.vx), put(out, s.vy), put(out, s.species), put(out, s.id);
  return s;
}

// --motion: pair distances within the φ range followed over `steps` steps (see the header).
void pair_motion(Simulation& sim, long steps) {
  using Key = std::pair<std::int64_t, std::int64_t>;
  const double windows[] = {1e-4, 1e-3, 3e-3, 1e-2, 3e-2};
  constexpr int nw = sizeof windows / sizeof windows[0];
  std::map<Key, double> previous, moving[nw], fixed[nw];
  long misses_moving[nw] = {}, misses_fixed[nw] = {}, evaluations = 0;
  std::vector<double> change;
  const Model& m = sim.model();
  for (long k = 0; k < steps; ++k) {
    const auto builds = sim.neighbor_list().builds();
    sim.step();
    if (sim.neighbor_list().builds() != builds)
      for (auto& f : fixed) f.clear();
    const State& s = sim.state();
    const NeighborList& list = sim.neighbor_list();
    for (std::size_t i = 0; i < s.size(); ++i)
      for (auto slot = list.start()[i]; slot < list.start()[i + 1]; ++slot) {
        const std::size_t j = list.neighbors()[slot];
        const double dx = min_image(s.x[i] - s.x[j], s.width, 1.0 / s.width), dy = s.y[i] - s.y[j];
        const double d = std::sqrt(dx * dx + dy * dy);
        if (d >= m.phi_range(s.species[i], s.species[j])) continue;
        const Key key{std::min(s.id[i], s.id[j]), std::max(s.id[i], s.id[j])};
        ++evaluations;
        if (auto it = previous.find(key); it != previous.end()) change.push_back(std::abs(d - it->second));
        previous[key] = d;
        for (int w = 0; w < nw; ++w) {
          auto mv = moving[w].find(key);
          if (mv == moving[w].end() || std::abs(d - mv->second) > windows[w]) ++misses_moving[w], moving[w][key] = d;
          auto fx = fixed[w].find(key);
          if (fx == fixed[w].end()) fixed[w][key] = d;
          if (fx == fixed[w].end() || std::abs(d - fx->second) > windows[w]) ++misses_fixed[w];
        }
      }
  }
  std::sort(change.begin(), change.end());
  std::printf("pairs within the phi range per grain and step: %.2f\n",
              static_cast<double>(evaluations) / static_cast<double>(steps * sim.state().size()));
  for (double q : {0.1, 0.5, 0.9, 0.99, 0.999})
    std::printf("|d(t + dt) - d(t)|, quantile %.3f: %.3e\n", q,
                change.empty() ? 0.0 : change[static_cast<std::size_t>(q * (change.size() - 1))]);
  for (int w = 0; w < nw; ++w)
    std::printf("window |d - d0| <= %.0e: misses %.4f (d0 reset at each miss), %.4f (d0 fixed at "
                "each list build)\n", windows[w],
                static_cast<double>(misses_moving[w]) / static_cast<double>(evaluations),
                static_cast<double>(misses_fixed[w]) / static_cast<double>(evaluations));
}

int run(int argc, char** argv) {
  Options o;
  for (int k = 1; k < argc; ++k) {
    auto next = [&]() -> const char* {
      if (k + 1 >= argc) usage("missing value");
      return argv[++k];
    };
    if (!std::strcmp(argv[k], "--case")) o.name = next();
    else if (!std::strcmp(argv[k], "--copies")) o.copies = std::atoi(next());
    else if (!std::strcmp(argv[k], "--steps")) o.steps = std::atol(next());
    else if (!std::strcmp(argv[k], "--repeat")) o.repeat = std::atoi(next());
    else if (!std::strcmp(argv[k], "--threads")) o.threads = std::atoi(next());
    else if (!std::strcmp(argv[k], "--cache")) o.cache = next();
    else if (!std::strcmp(argv[k], "--start")) o.start = next();
    else if (!std::strcmp(argv[k], "--theta")) o.theta = std::atof(next());
    else if (!std::strcmp(argv[k], "--motion")) o.motion = true;
    else if (!std::strcmp(argv[k], "--phi-tolerance")) o.phi_tolerance = std::atof(next());
    else if (!std::strcmp(argv[k], "--set")) o.sets.emplace_back(next());
    else usage("unknown option");
  }
  if (o.copies < 1 || o.steps < 1 || o.repeat < 1) usage("counts must be positive");
  if (!o.start.empty() && !(o.theta >= 0)) usage("--start needs --theta");
  if (!o.start.empty()) o.name = std::filesystem::path(o.start).stem().string();
  State base;
  if (o.start.empty()) {
    base = settled_base(o);
  } else {
    base = io::read_state_csv(o.start, make_model(o, 1).size_ratio).state;
    if (!(base.width > 0)) usage("--start: the state file does not give its width");
  }
  const Model model = make_model(o, o.copies, base.size(), base.width);
  const State start = o.copies == 1 ? base : tile_side_by_side(base, o.copies);
  if (o.motion) {
    Simulation sim(model, start);
    for (int k = 0; k < 20; ++k) sim.step();
    pair_motion(sim, o.steps);
    return 0;
  }
  std::vector<double> rates;
  for (int r = 0; r < o.repeat; ++r) {
    Simulation sim(model, start);
    sim.set_threads(o.threads);
    for (int k = 0; k < 20; ++k) sim.step();
    const auto builds = sim.neighbor_list().builds();
    const std::int64_t evals = sim.phi_cache() ? sim.phi_cache()->evaluations() : 0;
#ifdef SHIELDS_BENCH_CALLGRIND
    CALLGRIND_TOGGLE_COLLECT;
#endif
    const auto t0 = std::chrono::steady_clock::now();
    for (long k = 0; k < o.steps; ++k) sim.step();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
#ifdef SHIELDS_BENCH_CALLGRIND
    CALLGRIND_TOGGLE_COLLECT;
#endif
    const double rate = static_cast<double>(start.size()) * static_cast<double>(o.steps) / s;
    rates.push_back(rate);
    std::printf(
        "%s n=%zu threads=%d steps=%ld builds=%lld pairs/grain=%.2f contacts/grain=%.2f: "
        "%.4e particle-steps/s\n",
        o.name.c_str(), start.size(), sim.threads(), o.steps,
        static_cast<long long>(sim.neighbor_list().builds() - builds),
        static_cast<double>(sim.neighbor_list().pair_count()) / static_cast<double>(start.size()),
        static_cast<double>(sim.observables().contacts) / static_cast<double>(start.size()), rate);
    if (const LazyPhi* c = sim.phi_cache())
      std::printf("  phi_tolerance=%g: phi evaluations per grain and step %.4f\n", o.phi_tolerance,
                  static_cast<double>(c->evaluations() - evals) /
                      (static_cast<double>(start.size()) * static_cast<double>(o.steps)));
  }
  std::sort(rates.begin(), rates.end());
  std::printf("best %.4e  median %.4e particle-steps/s\n", rates.back(), rates[rates.size() / 2]);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {  // a bad --set, an unreadable --start
    std::fprintf(stderr, "bench_step: %s\n", e.what());
    return 2;
  }
}
