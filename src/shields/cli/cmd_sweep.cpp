// `shields plan PLAN.toml`, `shields sweep PLAN.toml --out DIR [--jobs N]` (also under mpirun) and
// `shields catalog DIR [--csv]`. The work is in src/shields/sweep/; docs in docs/sweep.md.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include <fmt/format.h>

#include "shields/cli/commands.hpp"
#include "shields/base/error.hpp"
#include "shields/model/options.hpp"
#include "shields/sweep/catalog.hpp"
#include "shields/sweep/plan.hpp"
#include "shields/sweep/sweep.hpp"

namespace shields::cli {

namespace {

std::string own_command_line() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::string raw((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::string out;
  for (char c : raw) out += c == '\0' ? ' ' : c;
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

}  // namespace

void add_cost_options(CLI::App& cmd, CostOptions& options) {
  cmd.add_option("--rates", options.rates,
                 "throughput for the cost estimate: STATIC,MOBILE particle-steps per core-second "
                 "(default: the recorded rates, docs/sweep.md)");
  cmd.add_option("--rates-from", options.rates_from,
                 "take the throughput from `shields bench --json` output saved in this file");
  cmd.add_option("--cores", options.cores,
                 "estimate the wall time on these core counts (local --jobs P or P MPI ranks; "
                 "default: this machine's cores)")
      ->delimiter(',')
      ->check(CLI::Range(1, 1 << 24));
}

sweep::Throughput cost_throughput(const CostOptions& options) {
  if (!options.rates.empty() && !options.rates_from.empty())
    throw Error("give --rates or --rates-from, not both");
  if (!options.rates.empty()) return sweep::parse_throughput(options.rates);
  if (!options.rates_from.empty()) return sweep::throughput_from_bench_json(options.rates_from);
  return sweep::recorded_throughput();
}

std::vector<int> cost_cores(const CostOptions& options) {
  if (!options.cores.empty()) return options.cores;
  return {sweep::available_cores()};
}

void add_plan_command(CLI::App& app) {
  struct Args {
    std::vector<std::string> plans;
    std::string config;
    bool json = false, cost_only = false;
    CostOptions cost;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("plan", "print the runs sweep plans expand to and what they "
                                             "will cost, without running them");
  cmd->add_option("plan", args->plans, "plan files (TOML; see docs/sweep.md)")->required();
  cmd->add_flag("--json", args->json, "one JSON object per run instead of a table (no costs)");
  cmd->add_flag("--cost", args->cost_only, "print only the cost estimate (per plan and in total)");
  cmd->add_option("--config", args->config,
                  "print the resolved configuration (TOML) of the run with this id");
  add_cost_options(*cmd, args->cost);
  cmd->callback([args] {
    if (!args->config.empty() && args->plans.size() != 1)
      throw Error("plan --config ID takes one plan file");
    std::vector<sweep::PlanCost> costs;
    const bool want_cost = !args->json && args->config.empty();
    const sweep::Throughput rates = want_cost ? cost_throughput(args->cost) : sweep::Throughput{};
    for (const auto& file : args->plans) {
      sweep::Plan plan = sweep::load_plan(file);
      std::vector<sweep::PlannedRun> runs = sweep::expand_plan(plan);
      if (args->config.empty())
        for (const auto& note : sweep::horizon_notes(runs))
          std::fprintf(stderr, "plan %s: note: %s\n", file.c_str(), note.c_str());
      if (!args->config.empty()) {
        for (const auto& run : runs)
          if (run.id == args->config) {
            std::string text = run.config.to_toml();
            if (!run.upstream.empty())
              text += fmt::format("\n# run.start_from is set by the sweep to DIR/runs/{}\n",
                                  run.upstream);
            std::fputs(text.c_str(), stdout);
            return;
          }
        throw Error(fmt::format("plan '{}' has no run '{}' (see `shields plan {}`)", file,
                                args->config, file));
      }
      if (!args->cost_only) {
        const std::string text = args->json ? sweep::format_plan_json(plan, runs)
                                            : sweep::format_plan_table(plan, runs);
        std::fputs(text.c_str(), stdout);
      }
      if (want_cost) costs.push_back(sweep::estimate_plan(file, runs, rates));
    }
    if (want_cost)
      std::fputs(sweep::format_costs(costs, rates, cost_cores(args->cost)).c_str(), stdout);
  });
}

void add_sweep_command(CLI::App& app) {
  struct Args {
    std::string plan, out, executable;
    std::string jobs, threads = "1", interval = "5";
    bool retry = false, quiet = false, no_mpi = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "sweep", "run every run of a plan on local cores (or over MPI ranks under mpirun), with a "
               "catalog in DIR/catalog.sqlite; the same command again resumes");
  cmd->add_option("plan", args->plan, "plan file (TOML; see docs/sweep.md)")->required();
  cmd->add_option("--out,-o", args->out, "sweep directory (new, or one made by this plan)")
      ->required();
  cmd->add_option("--jobs,-j", args->jobs,
                  fmt::format("runs at a time, 1 to {} (default: all cores; under MPI: per rank, "
                              "default 1; never more than the plan's runs)",
                              max_jobs));
  cmd->add_option("--threads-per-run", args->threads, "OpenMP threads of each run (default 1)");
  cmd->add_flag("--retry-failed", args->retry, "run the failed and skipped runs again");
  cmd->add_flag("--quiet,-q", args->quiet, "no progress lines");
  cmd->add_option("--progress-interval", args->interval,
                  "seconds between progress lines (default 5)");
  cmd->add_flag("--no-mpi", args->no_mpi, "never initialise MPI, even under mpirun");
  cmd->add_option("--shields", args->executable,
                  "the shields binary that runs each simulation (default: this one)");
  cmd->callback([args] {
    sweep::SweepOptions opt;
    opt.plan = args->plan;
    opt.out = args->out;
    // Converted here, checked by the library (model/options.hpp) as the Python module's are.
    if (!args->jobs.empty()) opt.jobs = parse_integer_option(args->jobs, opt_jobs);
    opt.threads_per_run =
        static_cast<int>(check_threads(parse_integer_option(args->threads, opt_threads_per_run)));
    opt.retry_failed = args->retry;
    opt.quiet = args->quiet;
    opt.progress_interval = parse_real_option(args->interval, opt_progress_interval);
    opt.executable = args->executable;
    opt.mpi = args->no_mpi ? sweep::MpiMode::Off : sweep::MpiMode::Auto;
    opt.command_line = own_command_line();
    throw Exit{sweep::run_sweep(opt)};
  });
}

void add_catalog_command(CLI::App& app) {
  struct Args {
    std::string dir;
    bool csv = false, all = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("catalog", "summarise a sweep's catalog, or export it (--csv)");
  cmd->add_option("dir", args->dir, "sweep directory (holds catalog.sqlite)")->required();
  cmd->add_flag("--csv", args->csv, "print the runs table as CSV (one row per run)");
  cmd->add_flag("--all-columns", args->all, "with --csv: also the config and summary columns");
  cmd->callback([args] {
    if (args->csv) {
      std::ostringstream os;
      sweep::export_csv(args->dir, os, args->all);
      std::fputs(os.str().c_str(), stdout);
    } else {
      std::fputs(sweep::catalog_summary(args->dir).c_str(), stdout);
    }
  });
}

}  // namespace shields::cli
