// `shields analyze DIR... [--out OUT]`: the derived results of docs/analysis.md from one or more sweep
// directories, as tidy CSV tables plus analysis.json (docs/analysis.md §6).
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "shields/analysis/sweep_analysis.hpp"
#include "shields/cli/commands.hpp"
#include "shields/base/error.hpp"
#include "shields/model/options.hpp"
#include "shields/sweep/catalog.hpp"

namespace shields::cli {

void add_analyze_command(CLI::App& app) {
  struct Args {
    std::vector<std::string> dirs;
    std::string out;
    std::size_t n_boot = 1000;
    std::uint64_t seed = 1;
    double confidence = 0.95;
    std::size_t flow_times = 4;
    double depth_bin = 1.0;
    bool quiet = false, force = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "analyze", "phase boundaries, Weibull fits, power laws, effective sizes and profiles from "
                 "sweep catalogs, as tidy tables (docs/analysis.md)");
  cmd->add_option("dirs", args->dirs, "sweep directories (each holds catalog.sqlite); analysed "
                                      "together")
      ->required();
  cmd->add_option("--out,-o", args->out, "where the tables go (default: FIRST_DIR/analysis)");
  cmd->add_option("--n-boot", args->n_boot, "bootstrap replicates of each Weibull fit (0: none; "
                                            "default 1000)")
      ->check(CLI::Range(std::size_t{0}, std::size_t{1000000}));
  cmd->add_option("--seed", args->seed, "bootstrap seed (default 1)");
  cmd->add_option("--confidence", args->confidence, "confidence of every interval (default 0.95)")
      ->check(CLI::Range(0.5, 0.9999));
  cmd->add_option("--flow-times", args->flow_times,
                  "flow curves at t_max k / N, k = 1..N (default 4)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{100}));
  cmd->add_option("--depth-bin", args->depth_bin, "failure-depth histogram bin (D_s, default 1)")
      ->check(CLI::Range(1e-3, 1e3));
  cmd->add_flag("--quiet,-q", args->quiet, "print nothing");
  cmd->add_flag("--force", args->force, "write into a non-empty --out (replacing its tables)");
  cmd->callback([args] {
    if (args->n_boot > 0 && args->n_boot < 20)
      throw Error(fmt::format("--n-boot {}: use 0 (no bootstrap) or at least 20", args->n_boot));
    std::vector<std::filesystem::path> dirs(args->dirs.begin(), args->dirs.end());
    check_distinct_directories(dirs);  // model/options.hpp, as the Python module checks them
    check_confidence(args->confidence);
    std::filesystem::path out =
        args->out.empty() ? dirs.front() / "analysis" : std::filesystem::path(args->out);
    std::error_code ec;
    if (!args->force && std::filesystem::exists(out, ec) &&
        (!std::filesystem::is_directory(out, ec) || !std::filesystem::is_empty(out, ec)))
      throw Error(fmt::format("--out '{}' exists and is not an empty directory: refusing to write "
                              "into it (--force replaces the tables there)",
                              out.string()));
    // Each catalog opened as `shields catalog` opens it before the analysis reads it: a regular
    // file (a fifo would block), an SQLite database of this schema version, complete, numbers in
    // its numeric columns (the analysis would read the text 'nan' as 0).
    for (const auto& dir : dirs) sweep::check_catalog_for_reading(dir);
    analysis::SweepAnalysisOptions opt;
    opt.n_boot = args->n_boot;
    opt.seed = args->seed;
    opt.confidence = args->confidence;
    opt.flow_times = args->flow_times;
    opt.depth_bin = args->depth_bin;
    analysis::SweepAnalysisResult res;
    try {
      res = analysis::analyze_sweeps(dirs, out, opt);
    } catch (const Error&) {
      throw;
    } catch (const std::filesystem::filesystem_error& e) {
      // The tables could not be written (a read-only medium, a full disk): an I/O failure.
      throw IoError(fmt::format("'{}': cannot write the analysis tables: {}",
                                e.path1().empty() ? out.string() : e.path1().string(),
                                e.code().message()));
    } catch (const std::runtime_error& e) {
      throw Error(e.what());
    }
    if (!args->quiet) {
      std::printf("analysed %zu done runs from %zu sweep(s); tables in %s\n", res.runs,
                  dirs.size(), out.string().c_str());
      for (const auto& l : res.lines) std::printf("  %s\n", l.c_str());
    }
  });
}

}  // namespace shields::cli
