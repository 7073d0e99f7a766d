// `shields bench [--json] [--quick] [--case NAME[,NAME...]]`: particle-steps per second of
// Simulation::step() on the reference cases (docs/performance.md).
//
// Every case starts from a settled bed: random placement, then a fixed number of steps at the
// case's own parameters (t = 30 tau_s, t = 5 with --quick). The scaling cases tile the settled
// 800-grain bed of width 50 side by side (the bed is periodic in x, so the copies join without
// overlap) and settle the tiled bed for a few hundred steps more, instead of settling 51200 grains
// from scratch. The measured block then runs whole steps until at least 2 s (0.3 s with --quick)
// of steady_clock time have passed.
//
// The developed-mobile cases (mobile_developed, mobile_developed_12800) start instead from a bed
// that has been mobile for a long time: the 800-grain bed run from the random placement at its
// case's Θ for develop_time (300 tau_s; 10 with --quick), the state a protocol-A run that never
// stops spends most of its t_max in. That state costs about a minute to make, so it is cached as a
// state CSV (round-trip precision) in $SHIELDS_BENCH_CACHE (default $XDG_CACHE_HOME/shields/bench
// or ~/.cache/shields/bench), named by its parameters; the 12 800-grain case tiles it 16 times and
// runs 20 tau_s more (2 with --quick) so that the copies decorrelate. The measured block of these
// cases runs for at least 5 s (0.3 s with --quick), hundreds of list builds of their rhythm.
//
// ramp_static is the bed protocol B holds for most of its steps: the 800-grain bed released at
// Θ = 0.35 (below its failure) that has come to rest under the flow, as protocol A stops it (a_max
// and max |v| below the thresholds; at most 800 tau_s, 20 with --quick; cached like the developed
// bed), and driven on at that Θ. The *_phi_tol cases are full_static, mobile_developed,
// mobile_developed_12800 and ramp_static with model.phi_tolerance = 1e-3 (docs/model.md §4) from
// the same start states, with speedup_vs_exact their CPU rate over the exact case's of the same
// invocation. --phi-tolerance E runs every case with model.phi_tolerance = E (the start states
// are the exact model's).
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "shields/cli/commands.hpp"
#include "shields/engine/placement.hpp"
#include "shields/engine/simulation.hpp"
#include "shields/io/state_file.hpp"
#include "shields/base/error.hpp"
#include "shields/model/model.hpp"
#include "shields/model/params.hpp"

namespace shields::cli {

namespace {

struct BenchCase {
  std::string name;
  std::int64_t n;
  double width;
  double b;
  double theta;
  double gamma;
  int threads = 0;  // Simulation::set_threads: 0 = the default (SHIELDS_THREADS, OMP_NUM_THREADS)
  double friction = 0;  // model.friction μ (0: the frictionless model)
  bool fluid = false;   // the coupled mixing-length fluid with the Dallavalle drag
  bool developed = false;  // start from the long-mobile bed (module comment), not a settled one
  bool at_rest = false;    // start from the bed settled at Θ = 0 until at rest (ramp_static)
  double phi_tolerance = 0;  // model.phi_tolerance (--phi-tolerance)
};

struct BenchResult {
  BenchCase c;
  int threads = 1;
  std::int64_t steps = 0;
  double seconds = 0;
  double rate = 0;  // particle-steps per second (steady_clock)
  double cpu_seconds = 0;  // CPU time of this thread over the measured block
  double cpu_rate = 0;     // particle-steps per CPU second: less sensitive to a loaded machine
  double process_cpu_seconds = 0;  // CPU time of all threads of the process over the block
  double process_cpu_rate = 0;
  std::int64_t list_builds = 0;  // neighbour-list builds during the measured block
  double fluid_fraction = 0;  // fluid_* cases: share of the wall time in the column updates
  double speedup = 0;  // threads_* cases: wall rate over the 1-thread rate of the same case
  double speedup_vs_exact = 0;  // *_phi_tol cases: CPU rate over the exact case's (same run)
  int rounds = 1;      // measurements the figures are the best of
  // Steps per neighbour-list build over the measured block (0: none built).
  double steps_per_list_build() const {
    return list_builds > 0 ? static_cast<double>(steps) / static_cast<double>(list_builds) : 0.0;
  }
};

constexpr std::int64_t base_n = 800;
constexpr double kBenchTolerance = 1e-3;  // the *_phi_tol cases
constexpr const char* kTolSuffix = "_phi_tol";

// The exact case a *_phi_tol case is measured against ("" for the others).
std::string exact_of(const std::string& name) {
  const std::string suffix = kTolSuffix;
  if (name.size() <= suffix.size() || name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
    return "";
  return name.substr(0, name.size() - suffix.size());
}
constexpr double base_width = 50.0;

std::vector<BenchCase> reference_cases() {
  std::vector<BenchCase> cases = {
      {"full_static", base_n, base_width, 4.0, 0.3, 0.25},
      {"full_mobile", base_n, base_width, 4.0, 1.0, 0.25},
      {"contact_only", base_n, base_width, 0.0, 0.3, 0.25},
      // The full model with tangential friction μ = 0.5 and rotation, static and mobile beds.
      {"friction_static", base_n, base_width, 4.0, 0.3, 0.25, 0, 0.5},
      {"friction_mobile", base_n, base_width, 4.0, 1.0, 0.25, 0, 0.5},
      // The two-way coupled fluid (fluid column solved every fluid.update_interval steps), below
      // and well above the threshold of transport.
      {"fluid_static", base_n, base_width, 0.0, 0.03, 0.25, 0, 0, true},
      {"fluid_mobile", base_n, base_width, 0.0, 0.5, 0.25, 0, 0, true},
      // A bed mobile for 300 tau_s at Θ = 0.5 (the runs of a sweep that never stop), and 16 tiles.
      {"mobile_developed", base_n, base_width, 4.0, 0.5, 0.25, 0, 0, false, true},
      {"mobile_developed_12800", 16 * base_n, 16 * base_width, 4.0, 0.5, 0.25, 0, 0, false, true},
      // Protocol B's hold: a bed come to rest under the flow, driven on below its failure.
      {"ramp_static", base_n, base_width, 4.0, 0.35, 0.25, 0, 0, false, false, true},
      // The same beds with model.phi_tolerance = 1e-3 (docs/model.md §4): speedup_vs_exact is the
      // rate over the exact case's of the same run.
      {"full_static_phi_tol", base_n, base_width, 4.0, 0.3, 0.25, 0, 0, false, false, false,
       kBenchTolerance},
      {"mobile_developed_phi_tol", base_n, base_width, 4.0, 0.5, 0.25, 0, 0, false, true, false,
       kBenchTolerance},
      {"mobile_developed_12800_phi_tol", 16 * base_n, 16 * base_width, 4.0, 0.5, 0.25, 0, 0,
       false, true, false, kBenchTolerance},
      {"ramp_static_phi_tol", base_n, base_width, 4.0, 0.35, 0.25, 0, 0, false, false, true,
       kBenchTolerance},
  };
  for (std::int64_t n : {800, 3200, 12800, 51200})
    cases.push_back({"scaling_N", n, static_cast<double>(n) / 16.0, 4.0, 0.3, 0.25});
  // The same n = 51200 bed with one and with two threads (the speed-up of the threaded engine).
  for (int t : {1, 2}) cases.push_back({"threads_51200", 51200, 3200.0, 4.0, 0.3, 0.25, t});
  return cases;
}

// The case names, in order, once each: "full_static, full_mobile, ...".
std::string case_names() {
  std::string out;
  std::vector<std::string> seen;
  for (const auto& c : reference_cases()) {
    if (std::find(seen.begin(), seen.end(), c.name) != seen.end()) continue;
    seen.push_back(c.name);
    out += (out.empty() ? "" : ", ") + c.name;
  }
  return out;
}

Model make_model(const BenchCase& c) {
  ParamSet p;
  p.set("system.n", c.n);
  p.set("system.width", c.width);
  p.set("model.b", c.b);
  p.set("model.theta", c.theta);
  p.set("model.friction", c.friction);
  p.set("model.phi_tolerance", c.phi_tolerance);
  if (c.fluid) {  // Γ is derived from the fluid's s and Ga (defaults)
    p.set("model.fluid_profile", std::string("mixing_length"));
    p.set("model.drag_law", std::string("dallavalle"));
  } else {
    p.set("model.gamma", c.gamma);
  }
  return Model::from_params(p);
}

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void run_for(Simulation& sim, std::int64_t steps) {
  for (std::int64_t k = 0; k < steps; ++k) sim.step();
}

std::int64_t steps_for_time(const Model& m, double t) {
  return static_cast<std::int64_t>(t / m.dt + 0.5);
}

BenchResult measure(const Model& model, const State& settled, const BenchCase& c, double target_s,
                    int threads) {
  Simulation sim(model, settled);
  sim.set_threads(c.threads > 0 ? c.threads : threads);
  // A few steps untimed so that caches and the neighbour list are warm.
  run_for(sim, 20);
  using clock = std::chrono::steady_clock;
  const std::int64_t builds_start = sim.neighbor_list().builds();
  const double cpu_start = thread_cpu_seconds();
  const double pcpu_start = process_cpu_seconds();
  const double fluid_start = sim.fluid_seconds();
  const auto start = clock::now();
  std::int64_t steps = 0;
  double elapsed = 0;
  do {
    sim.step();
    ++steps;
    elapsed = std::chrono::duration<double>(clock::now() - start).count();
  } while (elapsed < target_s);
  const double cpu = thread_cpu_seconds() - cpu_start;
  const double pcpu = process_cpu_seconds() - pcpu_start;
  BenchResult r;
  r.c = c;
  r.threads = sim.threads();
  r.list_builds = sim.neighbor_list().builds() - builds_start;
  r.fluid_fraction = (sim.fluid_seconds() - fluid_start) / elapsed;
  r.process_cpu_seconds = pcpu;
  r.process_cpu_rate = pcpu > 0 ? static_cast<double>(c.n) * static_cast<double>(steps) / pcpu : 0.0;
  r.steps = steps;
  r.seconds = elapsed;
  r.rate = static_cast<double>(c.n) * static_cast<double>(steps) / elapsed;
  r.cpu_seconds = cpu;
  r.cpu_rate = cpu > 0 ? static_cast<double>(c.n) * static_cast<double>(steps) / cpu : 0.0;
  return r;
}

std::filesystem::path bench_cache_dir() {
  if (const char* d = std::getenv("SHIELDS_BENCH_CACHE"); d && *d) return d;
  if (const char* d = std::getenv("XDG_CACHE_HOME"); d && *d)
    return std::filesystem::path(d) / "shields" / "bench";
  if (const char* d = std::getenv("HOME"); d && *d)
    return std::filesystem::path(d) / ".cache" / "shields" / "bench";
  return std::filesystem::temp_directory_path() / "shields-bench";
}

// The start states of the cases, each made once: settled 800-grain beds, developed mobile ones,
// and their tilings.
class StartStates {
 public:
  StartStates(bool quick, bool progress, int threads)
      : quick_(quick), progress_(progress), threads_(threads) {}

  State for_case(const BenchCase& c) {
    const std::int64_t copies = c.n / base_n;
    if (copies * base_n != c.n || c.width != base_width * static_cast<double>(copies))
      throw Error("bench: a case must be a whole number of 800-grain, width-50 tiles");
    const State& base = c.developed || c.at_rest ? released(c) : settled(c);
    if (copies == 1) return base;
    const auto key = std::make_tuple(c.n, c.b, c.theta, c.gamma, c.friction, c.fluid, c.developed);
    if (auto it = tiled_.find(key); it != tiled_.end()) return it->second;
    const std::int64_t steps = c.developed ? steps_for_time(make_model(c), quick_ ? 2.0 : 20.0)
                                           : (quick_ ? 50 : 300);
    say("bench: tiling %lld copies, running %lld steps ...\n", static_cast<long long>(copies),
        static_cast<long long>(steps));
    BenchCase exact = c;  // start states are the exact model's
    exact.phi_tolerance = 0;
    Simulation sim(make_model(exact), tile_side_by_side(base, static_cast<int>(copies)));
    sim.set_threads(threads_);
    run_for(sim, steps);
    return tiled_.emplace(key, sim.state()).first->second;
  }

 private:
  // The 800-grain exact model of a case (its start states are made without a φ tolerance).
  static BenchCase base_of(const BenchCase& c) {
    BenchCase base = c;
    base.n = base_n;
    base.width = base_width;
    base.phi_tolerance = 0;
    return base;
  }

  template <class... Args>
  void say(const char* format, Args... args) const {
    if (progress_) std::fprintf(stderr, format, args...);
  }

  // The 800-grain bed after settle time at the case's parameters (full_static and scaling_N share
  // one).
  const State& settled(const BenchCase& c) {
    const auto key = std::make_tuple(c.b, c.theta, c.gamma, c.friction, c.fluid);
    if (auto it = settled_.find(key); it != settled_.end()) return it->second;
    const Model m = make_model(base_of(c));
    const double t = quick_ ? 5.0 : 30.0;
    say("bench: settling n=%lld b=%g theta=%g for t=%g ...\n", static_cast<long long>(base_n), c.b,
        c.theta, t);
    Simulation sim(m, random_placement(m));
    run_for(sim, steps_for_time(m, t));
    return settled_.emplace(key, sim.state()).first->second;
  }

  // The 800-grain bed released from the random placement at the case's Θ and run for develop time
  // (the developed cases) or until it is at rest (ramp_static), from the disk cache when it holds
  // it.
  const State& released(const BenchCase& c) {
    auto& memo = c.at_rest ? rest_ : developed_;
    const auto key = std::make_tuple(c.b, c.theta, c.gamma, c.friction, c.fluid);
    if (auto it = memo.find(key); it != memo.end()) return it->second;
    const Model m = make_model(base_of(c));
    const double t = c.at_rest ? (quick_ ? 20.0 : 800.0) : (quick_ ? 10.0 : 300.0);
    const std::string name =
        fmt::format("{}_n{}_w{}_b{}_theta{}_gamma{}_mu{}_t{}.csv", c.at_rest ? "rest" : "developed",
                    base_n, base_width, c.b, c.theta, c.gamma, c.friction, t);
    State state = cached(name, m, t, [&] {
      say(c.at_rest ? "bench: releasing n=%lld b=%g at theta=%g until at rest (at most t=%g) ...\n"
                    : "bench: developing n=%lld b=%g theta=%g for t=%g ...\n",
          static_cast<long long>(base_n), c.b, c.theta, t);
      Simulation sim(m, random_placement(m));
      const std::int64_t steps = steps_for_time(m, t);
      for (std::int64_t k = 0; k < steps && !(c.at_rest && k > 1000 && sim.at_rest()); ++k)
        sim.step();
      return sim.state();
    });
    return memo.emplace(key, std::move(state)).first->second;
  }

  // A start state from the cache file `name` (a state CSV written at time `t`), or made by `make`
  // and cached there.
  template <class Make>
  State cached(const std::string& name, const Model& m, double t, Make&& make) {
    const std::filesystem::path file = bench_cache_dir() / name;
    std::error_code ec;
    if (std::filesystem::exists(file, ec)) {
      try {
        io::LoadedState loaded = io::read_state_csv(file, m.size_ratio);
        if (loaded.state.size() == static_cast<std::size_t>(base_n) &&
            loaded.state.width == base_width && loaded.time == t) {
          say("bench: start state from %s\n", file.c_str());
          return std::move(loaded.state);
        }
      } catch (const Error&) {
      }
      say("bench: %s does not hold this bed; making it again\n", file.c_str());
    }
    State state = make();
    try {
      std::filesystem::create_directories(file.parent_path());
      const auto tmp = std::filesystem::path(file) += ".tmp";
      io::write_state_csv(tmp, state, m, t);
      std::filesystem::rename(tmp, file);
      say("bench: cached in %s\n", file.c_str());
    } catch (const std::exception& e) {
      say("bench: could not cache the start state (%s); going on without\n", e.what());
    }
    return state;
  }

  bool quick_, progress_;
  int threads_;
  std::map<std::tuple<double, double, double, double, bool>, State> settled_, developed_, rest_;
  std::map<std::tuple<std::int64_t, double, double, double, double, bool, bool>, State> tiled_;
};

std::vector<BenchResult> run_cases(const std::string& only, bool quick, bool progress,
                                   int threads, int repeat, double phi_tolerance) {
  // --case A,B,...: those cases, in the reference order.
  std::vector<std::string> names;
  for (std::size_t p = 0; !only.empty() && p <= only.size();) {
    const std::size_t comma = std::min(only.find(',', p), only.size());
    names.push_back(only.substr(p, comma - p));
    p = comma + 1;
  }
  const std::vector<BenchCase> all = reference_cases();
  std::vector<BenchCase> cases;
  for (const auto& name : names)
    if (std::none_of(all.begin(), all.end(), [&](const BenchCase& c) { return c.name == name; }))
      throw Error(fmt::format("bench: no case '{}' (cases: {})", name, case_names()));
  for (auto c : all)
    if (names.empty() || std::find(names.begin(), names.end(), c.name) != names.end()) {
      if (phi_tolerance > 0) c.phi_tolerance = phi_tolerance;
      cases.push_back(c);
    }
  StartStates start_states(quick, progress, threads);
  std::vector<State> starts;
  for (const auto& c : cases) starts.push_back(start_states.for_case(c));
  // Rounds: every case once per round, in turn, keeping each case's fastest measurement, so that
  // the slow phases of a shared machine hit every case alike (docs/performance.md).
  std::vector<BenchResult> results(cases.size());
  for (int round = 0; round < repeat; ++round) {
    for (std::size_t k = 0; k < cases.size(); ++k) {
      const BenchCase& c = cases[k];
      if (progress)
        std::fprintf(stderr, "bench: measuring %s n=%lld (round %d of %d) ...\n", c.name.c_str(),
                     static_cast<long long>(c.n), round + 1, repeat);
      const double target_s = quick ? 0.3 : (c.developed ? 5.0 : 2.0);
      BenchResult r = measure(make_model(c), starts[k], c, target_s, threads);
      if (round == 0 || r.rate > results[k].rate) results[k] = r;
      results[k].rounds = round + 1;
    }
  }
  for (auto& r : results)
    if (r.c.name.rfind("threads_", 0) == 0 && r.c.threads != 1)
      for (const auto& q : results)
        if (q.c.name == r.c.name && q.c.threads == 1 && q.rate > 0) r.speedup = r.rate / q.rate;
  for (auto& r : results)
    if (const std::string exact = exact_of(r.c.name); !exact.empty())
      for (const auto& q : results)
        if (q.c.name == exact && q.cpu_rate > 0) r.speedup_vs_exact = r.cpu_rate / q.cpu_rate;
  return results;
}

}  // namespace

void add_bench_command(CLI::App& app) {
  struct Args {
    bool json = false, quick = false;
    std::string only;
    int threads = 0;
    int repeat = 1;
    double phi_tolerance = 0;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "bench", "measure particle-steps per second of the engine on the reference cases");
  cmd->add_flag("--json", args->json, "print the results as JSON");
  cmd->add_flag("--quick", args->quick, "short settling and 0.3 s measurements (a smoke test)");
  cmd->add_option("--case", args->only,
                  "run these cases (NAME or NAME,NAME,...): " + case_names());
  cmd->add_option("--threads", args->threads,
                  "threads per run (0: SHIELDS_THREADS or OMP_NUM_THREADS; runs below 4000 grains "
                  "use one; the threads_* cases set their own)");
  cmd->add_option("--repeat", args->repeat,
                  "measure every case this many times, in turn, and report each case's best "
                  "(for noisy, shared machines)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--phi-tolerance", args->phi_tolerance,
                  "run the cases with model.phi_tolerance = E (docs/model.md §4; default 0, the "
                  "exact model)");
  cmd->callback([args] {
    const auto results = run_cases(args->only, args->quick, /*progress=*/true, args->threads,
                                   args->repeat, args->phi_tolerance);
    if (args->json) {
      nlohmann::json cases = nlohmann::json::array();
      for (const auto& r : results)
        cases.push_back({{"name", r.c.name},
                         {"n", r.c.n},
                         {"width", r.c.width},
                         {"b", r.c.b},
                         {"theta", r.c.theta},
                         {"gamma", r.c.gamma},
                         {"friction", r.c.friction},
                         {"threads", r.threads},
                         {"measured_steps", r.steps},
                         {"measured_seconds", r.seconds},
                         {"measured_list_builds", r.list_builds},
                         {"steps_per_list_build", r.steps_per_list_build()},
                         {"start", r.c.developed ? "developed_mobile"
                                   : r.c.at_rest  ? "at_rest"
                                                  : "settled"},
                         {"phi_tolerance", r.c.phi_tolerance},
                         {"measured_cpu_seconds", r.cpu_seconds},
                         {"particle_steps_per_second", r.rate},
                         {"particle_steps_per_cpu_second", r.cpu_rate},
                         {"measured_process_cpu_seconds", r.process_cpu_seconds},
                         {"particle_steps_per_process_cpu_second", r.process_cpu_rate},
                         {"speedup_vs_1_thread", r.speedup},
                         {"speedup_vs_exact", r.speedup_vs_exact},
                         {"fluid_update_fraction", r.fluid_fraction},
                         {"best_of", r.rounds}});
      nlohmann::json out = {{"cases", cases}};
      std::puts(out.dump(2).c_str());
    } else {
      std::string text = fmt::format(
          "{:<30} {:>6} {:>7} {:>4} {:>6} {:>6} {:>7} {:>7} {:>8} {:>13} {:>14} {:>14}\n", "case",
          "n", "width", "b", "theta", "gamma", "threads", "steps", "seconds", "steps/rebuild",
          "p-steps/s", "p-steps/cpu-s");
      for (const auto& r : results)
        text += fmt::format(
            "{:<30} {:>6} {:>7g} {:>4g} {:>6g} {:>6g} {:>7} {:>7} {:>8.3f} {:>13.1f} {:>14.4e} "
            "{:>14.4e}\n",
            r.c.name, r.c.n, r.c.width, r.c.b, r.c.theta, r.c.gamma, r.threads, r.steps, r.seconds,
            r.steps_per_list_build(), r.rate, r.cpu_rate);
      for (const auto& r : results)
        if (r.speedup_vs_exact > 0)
          text += fmt::format("{}: {:.2f}x the exact {} (CPU rates)\n", r.c.name,
                              r.speedup_vs_exact, exact_of(r.c.name));
      for (const auto& r : results)
        if (r.c.fluid)
          text += fmt::format("{}: the fluid column updates took {:.2f} % of the wall time\n",
                              r.c.name, 100.0 * r.fluid_fraction);
      std::fputs(text.c_str(), stdout);
    }
    throw Exit{0};
  });
}

}  // namespace shields::cli
