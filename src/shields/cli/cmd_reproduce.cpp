// `shields reproduce FIGURE|all --scale smoke|small|paper --out DIR`: runs the sweep plans of the
// figures (examples/reproduce/<scale>/<plan>.toml, listed in examples/reproduce/figures.toml)
// through the sweep engine (so a second call resumes), analyses them together (`shields analyze`)
// and draws the figures with python/figures/make_figures.py. See docs/reproduction.md.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <iterator>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "shields/analysis/sweep_analysis.hpp"
#include "shields/cli/commands.hpp"
#include "shields/base/error.hpp"
#include "shields/model/params_toml.hpp"
#include "shields/sweep/catalog.hpp"
#include "shields/sweep/cost.hpp"
#include "shields/sweep/mpi.hpp"
#include "shields/sweep/plan.hpp"
#include "shields/sweep/sweep.hpp"
#include "shields/base/durable_file.hpp"

namespace shields::cli {

namespace fs = std::filesystem;

fs::path exe_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

fs::path first_found(const std::vector<fs::path>& tries,
                     const std::function<bool(const fs::path&)>& found,
                     const std::string& message) {
  std::error_code ec;
  for (const auto& t : tries)
    if (found(t)) return fs::weakly_canonical(t, ec);
  std::string list;
  for (const auto& t : tries) list += "\n  " + t.string();
  throw Error(message + "; looked in:" + list);
}

namespace {

struct FigureSpec {
  std::string name, title;
  std::vector<std::string> plans;     // needed at every scale
  std::vector<std::string> optional;  // run where the scale has them (e.g. paper's stopping.toml)
};


// examples/reproduce: --plans, $SHIELDS_REPRODUCE_DIR, next to the binary (build/bin/../../), or
// under the working directory.
fs::path find_plans_dir(const std::string& given) {
  std::vector<fs::path> tries;
  if (!given.empty()) tries.push_back(given);
  if (const char* e = std::getenv("SHIELDS_REPRODUCE_DIR")) tries.push_back(e);
  if (const fs::path bin = exe_dir(); !bin.empty()) {
    tries.push_back(bin / "../../examples/reproduce");
    tries.push_back(bin / "../examples/reproduce");
    tries.push_back(bin / "../share/shields/examples/reproduce");
  }
  tries.push_back(fs::current_path() / "examples/reproduce");
  return first_found(
      tries,
      [](const fs::path& t) {
        std::error_code ec;
        return fs::exists(t / "figures.toml", ec);
      },
      "cannot find examples/reproduce/figures.toml (give --plans DIR)");
}

std::vector<FigureSpec> read_manifest(const fs::path& file) {
  check_input_file(file, "figure manifest");
  std::ifstream in(file, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const toml::table doc = parse_toml_document(text, file.string());
  std::vector<FigureSpec> out;
  const auto* figs = doc["figures"].as_table();
  if (!figs) throw Error(fmt::format("{}: needs [figures.<name>] tables", file.string()));
  for (const auto& [name, node] : *figs) {
    FigureSpec f;
    f.name = std::string(name.str());
    const auto* t = node.as_table();
    if (!t) throw Error(fmt::format("{}: figures.{} must be a table", file.string(), f.name));
    f.title = t->get("title") ? t->get("title")->value_or(std::string()) : "";
    for (auto [key, list] : {std::pair{"plans", &f.plans}, std::pair{"optional", &f.optional}})
      if (const auto* arr = t->get(key) ? t->get(key)->as_array() : nullptr)
        for (const auto& el : *arr)
          if (auto s = el.value<std::string>()) list->push_back(*s);
    if (f.plans.empty())
      throw Error(fmt::format("{}: figures.{} needs plans = [..]", file.string(), f.name));
    out.push_back(std::move(f));
  }
  return out;
}

int mpi_rank_from_environment() {
  for (const char* v : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK", "SLURM_PROCID"})
    if (const char* e = std::getenv(v)) return std::atoi(e);
  return 0;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Runs argv (no shell); returns the exit status (exit_cannot_execute if it could not start).
int run_process(const std::vector<std::string>& argv) {
  std::fflush(stdout);
  std::fflush(stderr);
  pid_t pid = fork();
  if (pid < 0) return exit_cannot_execute;
  if (pid == 0) {
    std::vector<char*> a;
    for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    execv(a[0], a.data());
    _exit(exit_cannot_execute);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

// `reproduce --dry-run`: each plan's runs and the cost estimate, per plan and in total.
void print_dry_run(const fs::path& dir, const std::vector<std::string>& plans,
                   const CostOptions& cost) {
  const sweep::Throughput rates = cost_throughput(cost);
  std::vector<sweep::PlanCost> costs;
  std::vector<sweep::PlannedRun> every_run;  // the horizons are compared across the plans
  for (const auto& p : plans) {
    const fs::path file = dir / (p + ".toml");
    const sweep::Plan plan = sweep::load_plan(file);
    auto runs = sweep::expand_plan(plan);
    std::printf("reproduce: plan %s: %zu runs\n", file.c_str(), runs.size());
    costs.push_back(sweep::estimate_plan(dir.filename().string() + "/" + p, runs, rates));
    std::move(runs.begin(), runs.end(), std::back_inserter(every_run));
  }
  for (const auto& note : sweep::horizon_notes(every_run))
    std::printf("reproduce: note: %s\n", note.c_str());
  std::fputs(sweep::format_costs(costs, rates, cost_cores(cost)).c_str(), stdout);
}

struct ReproduceArgs {
  std::string figure, scale = "smoke", out, plans, python = "/usr/bin/python3", script;
  int jobs = 0;
  std::size_t n_boot = 1000;
  bool no_figures = false, quiet = false, list = false, retry = false, dry_run = false;
  CostOptions cost;
};

void list_figures(const std::vector<FigureSpec>& figures) {
  for (const auto& f : figures) {
    std::string p;
    for (const auto& s : f.plans) p += (p.empty() ? "" : ", ") + s;
    for (const auto& s : f.optional) p += ", " + s + " (where the scale has it)";
    std::printf("%-12s %s  (plans: %s)\n", f.name.c_str(), f.title.c_str(), p.c_str());
  }
}

// The figures named (or all), refused if there is none of that name.
std::vector<const FigureSpec*> choose_figures(const std::vector<FigureSpec>& figures,
                                              const std::string& name) {
  std::vector<const FigureSpec*> chosen;
  for (const auto& f : figures)
    if (name == "all" || f.name == name) chosen.push_back(&f);
  if (chosen.empty()) {
    std::string names;
    for (const auto& f : figures) names += " " + f.name;
    throw Error(fmt::format("reproduce: no figure '{}'; figures:{} (or all)", name, names));
  }
  return chosen;
}

// The plans the figures need at this scale (each once, in order), every one present in `dir`.
std::vector<std::string> plans_of(const std::vector<const FigureSpec*>& chosen,
                                  const fs::path& dir) {
  std::vector<std::string> plans;
  auto add = [&](const std::string& p) {
    if (std::find(plans.begin(), plans.end(), p) == plans.end()) plans.push_back(p);
  };
  for (const auto* f : chosen) {
    for (const auto& p : f->plans) add(p);
    for (const auto& p : f->optional)
      if (fs::exists(dir / (p + ".toml"))) add(p);
  }
  for (const auto& p : plans)
    if (!fs::exists(dir / (p + ".toml")))
      throw Error(fmt::format("reproduce: plan {} is missing", (dir / (p + ".toml")).string()));
  return plans;
}

// MPI starts once per process: under mpirun, one sweep per call.
[[noreturn]] void refuse_several_sweeps_under_mpi(const ReproduceArgs& a, const fs::path& dir,
                                     const std::vector<std::string>& plans) {
  std::string cmds;
  for (const auto& p : plans)
    cmds += fmt::format("\n  mpirun ... shields sweep {} --out {}", (dir / (p + ".toml")).string(),
                        (fs::path(a.out) / "sweeps" / p).string());
  throw Error(fmt::format(
      "reproduce under an MPI launcher runs one sweep per call (MPI starts once per process); "
      "run{}\nthen `shields reproduce {} --scale {} --out {}` without mpirun to analyse and "
      "draw",
      cmds, a.figure, a.scale, a.out));
}

// The plan's cost as --dry-run estimates it (at the rates of --rates / --rates-from, or the
// recorded ones) against the CPU its catalog has spent, SUM(cpu_seconds) over every start and
// resume: estimate_core_hours, actual_core_hours and their ratio in the record.
void record_cost(const ReproduceArgs& a, const std::string& name, const sweep::SweepOptions& opt,
                 nlohmann::ordered_json& entry) {
  try {
    const sweep::PlanCost est = sweep::estimate_plan(
        name, sweep::expand_plan(sweep::load_plan(opt.plan)), cost_throughput(a.cost));
    const double actual = sweep::catalog_cpu_seconds(opt.out) / 3600.0;
    const double estimate = est.core_seconds / 3600.0;
    entry["estimate_core_hours"] = estimate;
    entry["actual_core_hours"] = actual;
    entry["actual_over_estimate"] = estimate > 0 ? actual / estimate : 0.0;
    if (!a.quiet)
      std::fprintf(stderr, "reproduce: %s: %.3g core-hours spent against %.3g estimated (%.2f)\n",
                   name.c_str(), actual, estimate, estimate > 0 ? actual / estimate : 0.0);
  } catch (const std::exception& ex) {
    entry["cost_note"] = std::string("no cost comparison: ") + ex.what();
  }
}

// Runs (or resumes) each plan's sweep into OUT/sweeps/<plan>; returns their directories and sets
// `worst` to the worst exit status of a sweep that ended. An interrupted sweep ends the command.
std::vector<fs::path> run_sweeps(const ReproduceArgs& a, const fs::path& dir,
                                 const std::vector<std::string>& plans,
                                 nlohmann::ordered_json& record, int& worst) {
  std::vector<fs::path> sweep_dirs;
  worst = exit_ok;
  for (const auto& p : plans) {
    sweep::SweepOptions opt;
    opt.plan = dir / (p + ".toml");
    opt.out = fs::path(a.out) / "sweeps" / p;
    if (a.jobs != 0) opt.jobs = a.jobs;  // checked by run_sweep (model/options.hpp)
    opt.quiet = a.quiet;
    opt.retry_failed = a.retry;
    opt.command_line =
        fmt::format("shields reproduce {} --scale {} --out {}", a.figure, a.scale, a.out);
    if (!a.quiet)
      std::fprintf(stderr, "reproduce: sweep %s -> %s\n", opt.plan.c_str(), opt.out.c_str());
    const auto t0 = std::chrono::steady_clock::now();
    const int rc = sweep::run_sweep(opt);
    record["sweeps"][p] = {{"plan", opt.plan.string()}, {"exit", rc},
                           {"wall_seconds", seconds_since(t0)}};
    record_cost(a, p, opt, record["sweeps"][p]);
    if (rc == sweep::kSweepInterrupted) {
      std::fprintf(stderr, "reproduce: interrupted; run the same command again to resume\n");
      throw Exit{rc};
    }
    if (rc != sweep::kSweepComplete && rc != sweep::kSweepSomeFailed) throw Exit{rc};
    if (rc == sweep::kSweepSomeFailed)
      std::fprintf(stderr, "reproduce: some runs of %s failed or were skipped (see `shields "
                           "catalog %s`); analysing the others\n",
                   p.c_str(), opt.out.c_str());
    worst = std::max(worst, rc);
    sweep_dirs.push_back(opt.out);
  }
  return sweep_dirs;
}

void analyse(const std::vector<fs::path>& sweep_dirs, const fs::path& out, std::size_t n_boot,
             nlohmann::ordered_json& record) {
  const auto t_an = std::chrono::steady_clock::now();
  analysis::SweepAnalysisOptions aopt;
  aopt.n_boot = n_boot;
  analysis::SweepAnalysisResult res;
  try {
    res = analysis::analyze_sweeps(sweep_dirs, out / "tables", aopt);
  } catch (const std::runtime_error& e) {
    throw Error(e.what());
  }
  record["analysis"] = {{"done_runs", res.runs}, {"wall_seconds", seconds_since(t_an)}};
  std::printf("reproduce: analysed %zu runs; tables in %s\n", res.runs, (out / "tables").c_str());
  for (const auto& l : res.lines) std::printf("  %s\n", l.c_str());
}

// python/figures/make_figures.py: --figures-script, else in the source tree of the plans
// (examples/reproduce/../../python) or of the binary (build/bin/../../python), else installed
// (bin/../share/shields/python). Found before any sweep runs, so that a missing script or
// interpreter is an error at the start, not after hours of runs.
fs::path find_figure_script(const ReproduceArgs& a, const fs::path& plans_dir) {
  std::vector<fs::path> tries;
  if (!a.script.empty()) {
    tries.push_back(a.script);
  } else {
    const fs::path rel = "python/figures/make_figures.py";
    tries.push_back(plans_dir / "../.." / rel);
    if (const fs::path bin = exe_dir(); !bin.empty()) {
      tries.push_back(bin / "../.." / rel);
      tries.push_back(bin / "../share/shields" / rel);
    }
  }
  return first_found(
      tries,
      [](const fs::path& t) {
        std::error_code ec;
        return fs::is_regular_file(t, ec);
      },
      "reproduce: figure script make_figures.py not found (give --figures-script FILE, or "
      "--no-figures)");
}

// Draws the chosen figures from OUT/tables into OUT/figures; returns the script's exit status.
int draw_figures(const ReproduceArgs& a, const fs::path& script,
                 const std::vector<const FigureSpec*>& chosen, nlohmann::ordered_json& record) {
  const fs::path out = a.out;
  std::vector<std::string> argv = {a.python, script.string(), "--tables",
                                   (out / "tables").string(), "--out",
                                   (out / "figures").string()};
  for (const auto* f : chosen) argv.push_back(f->name);
  const auto t_fig = std::chrono::steady_clock::now();
  const int rc = run_process(argv);
  record["figures"] = {{"exit", rc}, {"wall_seconds", seconds_since(t_fig)}};
  if (rc == exit_cannot_execute) throw Error(fmt::format("reproduce: cannot run {}", a.python));
  return rc;
}

// OUT/results.md: the markdown tables of every result (python/figures/results_tables.py, next to
// the figure script). A failure here is reported and does not fail the reproduction: the tables
// and figures are the results, this is their digest.
void write_results_digest(const ReproduceArgs& a, const fs::path& figure_script,
                          nlohmann::ordered_json& record) {
  const fs::path script = figure_script.parent_path() / "results_tables.py";
  const fs::path out = fs::path(a.out) / "results.md";
  if (!fs::exists(script)) {
    std::fprintf(stderr, "reproduce: %s not found; no results.md\n", script.c_str());
    return;
  }
  const int rc = run_process({a.python, script.string(), "--tables",
                              (fs::path(a.out) / "tables").string(), "--out", out.string()});
  record["results_md"] = {{"exit", rc}, {"file", out.string()}};
  if (rc != exit_ok)
    std::fprintf(stderr, "reproduce: results_tables.py exited %d; no results.md\n", rc);
  else if (!a.quiet)
    std::printf("reproduce: results (markdown tables) in %s\n", out.c_str());
}

void reproduce(const ReproduceArgs& a) {
  const auto t_start = std::chrono::steady_clock::now();
  const fs::path plans_dir = find_plans_dir(a.plans);
  const auto figures = read_manifest(plans_dir / "figures.toml");
  if (a.list) return list_figures(figures);
  if (a.figure.empty()) throw Error("reproduce: give a figure name or all (see --list)");
  if (a.out.empty() && !a.dry_run) throw Error("reproduce: --out DIR is required");
  const auto chosen = choose_figures(figures, a.figure);
  const fs::path dir = plans_dir / a.scale;
  const auto plans = plans_of(chosen, dir);
  if (a.dry_run) return print_dry_run(dir, plans, a.cost);
  const bool mpi = sweep::launched_by_mpi();
  if (mpi && plans.size() > 1) refuse_several_sweeps_under_mpi(a, dir, plans);
  const fs::path script = a.no_figures ? fs::path() : find_figure_script(a, plans_dir);
  if (!a.no_figures && a.python.find('/') != std::string::npos && !fs::exists(a.python))
    throw Error(fmt::format("reproduce: python interpreter {} not found (--python, or "
                            "--no-figures)",
                            a.python));

  const fs::path out = a.out;
  fs::create_directories(out / "sweeps");
  nlohmann::ordered_json record;
  record["figure"] = a.figure;
  record["scale"] = a.scale;
  record["jobs"] = a.jobs > 0 ? a.jobs : sweep::available_cores();
  record["sweeps"] = nlohmann::ordered_json::object();
  int worst = exit_ok;
  const auto sweep_dirs = run_sweeps(a, dir, plans, record, worst);
  if (mpi && mpi_rank_from_environment() != 0) return;  // rank 0 analyses and draws
  analyse(sweep_dirs, out, a.n_boot, record);
  const int fig_rc = a.no_figures ? exit_ok : draw_figures(a, script, chosen, record);
  if (!a.no_figures) write_results_digest(a, script, record);
  record["total_wall_seconds"] = seconds_since(t_start);
  write_file_durably(out / "reproduce.json", record.dump(2) + "\n");
  std::printf("reproduce: %s at scale %s in %.1f s; record in %s\n", a.figure.c_str(),
              a.scale.c_str(), seconds_since(t_start), (out / "reproduce.json").c_str());
  if (fig_rc != exit_ok) throw Exit{fig_rc == exit_bad_input ? exit_bad_input : exit_internal_error};
  if (worst != exit_ok) throw Exit{worst};
}

}  // namespace

void add_reproduce_command(CLI::App& app) {
  auto args = std::make_shared<ReproduceArgs>();
  CLI::App* cmd = app.add_subcommand(
      "reproduce", "run the sweeps of a figure (or all), analyse them and draw the figures "
                   "(docs/reproduction.md)");
  cmd->add_option("figure", args->figure, "figure name (see --list) or all");
  cmd->add_option("--scale", args->scale,
                  "smoke (a minute), small (a quarter of an hour on 2 cores), medium (about 2 "
                  "hours on 2 cores) or paper (the study's conditions, for a cluster)")
      ->check(CLI::IsMember({"smoke", "small", "medium", "paper"}));
  cmd->add_option("--out,-o", args->out, "output directory: sweeps/, tables/, figures/, "
                                         "reproduce.json");
  cmd->add_option("--jobs,-j", args->jobs, "runs at a time (default: all cores)")
      ->check(CLI::Range(1, 1 << 20));
  cmd->add_option("--plans", args->plans, "the examples/reproduce directory (default: found "
                                          "next to the binary or in the working directory)");
  cmd->add_option("--python", args->python, "python interpreter with matplotlib (default "
                                            "/usr/bin/python3)");
  cmd->add_option("--figures-script", args->script,
                  "the figure script (default: python/figures/make_figures.py of the source tree)");
  cmd->add_option("--n-boot", args->n_boot, "bootstrap replicates of each Weibull fit")
      ->check(CLI::Range(std::size_t{0}, std::size_t{1000000}));
  cmd->add_flag("--no-figures", args->no_figures, "run and analyse, do not draw");
  cmd->add_flag("--retry-failed", args->retry, "run the failed and skipped runs of the sweeps again");
  cmd->add_flag("--list", args->list, "list the figures and their plans, and exit");
  cmd->add_flag("--dry-run", args->dry_run,
                "print the plans the figures need and their estimated cost, run nothing");
  add_cost_options(*cmd, args->cost);
  cmd->add_flag("--quiet,-q", args->quiet, "no progress lines from the sweeps");
  cmd->callback([args] { reproduce(*args); });
}

}  // namespace shields::cli
