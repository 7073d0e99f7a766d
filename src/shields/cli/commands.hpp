#pragma once
// Each subcommand lives in its own cli/cmd_<name>.cpp and registers itself on the top-level app.
// A subcommand's callback returns through shields::cli::Exit (an exit code) so that main() decides
// how the process ends; errors are reported as shields::Error (see base/error.hpp).
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "shields/sweep/cost.hpp"

namespace shields::cli {

// Thrown by a subcommand callback to end the process with a given status.
struct Exit {
  int code;
};

// Options of the cost estimate, shared by `shields plan` and `shields reproduce --dry-run`.
struct CostOptions {
  std::string rates, rates_from;
  std::vector<int> cores;
};
void add_cost_options(CLI::App& cmd, CostOptions& options);
sweep::Throughput cost_throughput(const CostOptions& options);
std::vector<int> cost_cores(const CostOptions& options);  // the given ones, or this machine's

void add_run_command(CLI::App& app);
void add_params_command(CLI::App& app);
void add_plan_command(CLI::App& app);
void add_sweep_command(CLI::App& app);
void add_catalog_command(CLI::App& app);
void add_analyze_command(CLI::App& app);
void add_reproduce_command(CLI::App& app);
void add_bench_command(CLI::App& app);
void add_render_command(CLI::App& app);
void add_schema_command(CLI::App& app);

// The directory of the running binary (empty if it cannot be read): what the binary runs or reads
// is found beside it, installed (bin/../share/shields) or in the source tree above a build tree
// (build/bin/../..); no source path is compiled in.
std::filesystem::path exe_dir();
// The first of `tries` that `found` accepts, made canonical; else an Error of `message` and the
// places looked in.
std::filesystem::path first_found(const std::vector<std::filesystem::path>& tries,
                                  const std::function<bool(const std::filesystem::path&)>& found,
                                  const std::string& message);

// The markdown tables of `shields schema --markdown WHICH` (summary | catalog).
std::string schema_markdown(const std::string& which);

}  // namespace shields::cli
