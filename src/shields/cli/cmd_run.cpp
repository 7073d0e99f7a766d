// `shields run CONFIG.toml [--set section.key=value ...] --out DIR` and `shields run --resume DIR`.
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "shields/cli/commands.hpp"
#include "shields/base/error.hpp"
#include "shields/model/options.hpp"
#include "shields/run/registry.hpp"
#include "shields/run/run.hpp"
#include "shields/run/signals.hpp"

namespace shields::cli {

void add_run_command(CLI::App& app) {
  struct Args {
    std::string config, resume, out, stop_at_step, max_wall, log_interval;
    std::vector<std::string> sets;
    bool force = false, quiet = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("run", "run one simulation (protocol " + protocol_name_list() + ")");
  cmd->add_option("config", args->config, "configuration file (TOML)");
  cmd->add_option("--out,-o", args->out, "output directory (must be new or empty)");
  cmd->add_option("--set,-s", args->sets, "override a parameter: section.key=value (repeatable)");
  cmd->add_option("--resume", args->resume, "continue the run in DIR from its checkpoint");
  cmd->add_flag("--force", args->force, "replace the results in a non-empty output directory");
  cmd->add_flag("--quiet,-q", args->quiet, "no progress line or final message");
  cmd->add_option("--stop-at-step", args->stop_at_step,
                  "write a checkpoint and stop (exit 3) at this step");
  cmd->add_option("--max-wall", args->max_wall,
                  "write a checkpoint and stop (exit 3) after this many wall seconds");
  cmd->add_option("--log-interval", args->log_interval,
                  "where stderr is not a terminal (a batch job's log): a progress line every this "
                  "many wall seconds (default 60; 0: none)");
  // Signals are recorded from the first instruction of the command (setup included).
  cmd->parse_complete_callback([] { install_stop_signals(); });
  cmd->callback([args, cmd] {
    // Converted here, checked by the library (model/options.hpp) as the Python module's are.
    RunOptions opt;
    opt.quiet = args->quiet;
    opt.force = args->force;
    if (cmd->count("--stop-at-step"))
      opt.stop_at_step = parse_integer_option(args->stop_at_step, opt_stop_at_step);
    if (cmd->count("--max-wall")) opt.max_wall_seconds = parse_real_option(args->max_wall, opt_max_wall);
    if (cmd->count("--log-interval"))
      opt.log_interval = parse_real_option(args->log_interval, opt_log_interval);
    if (!args->resume.empty()) {
      if (!args->config.empty() || !args->sets.empty())
        throw Error("--resume DIR takes no configuration or --set: the run continues as started");
      if (!args->out.empty() &&
          std::filesystem::weakly_canonical(args->out) != std::filesystem::weakly_canonical(args->resume))
        throw Error(fmt::format("--resume '{}' continues the run in that directory: --out '{}' is "
                                "not taken (drop it, or copy the directory first)",
                                args->resume, args->out));
      opt.out = args->resume;
      throw Exit{resume_run(opt)};
    }
    if (args->config.empty()) throw Error("run: give a CONFIG.toml (or --resume DIR)");
    if (args->out.empty()) throw Error("run: give --out DIR");
    ParamSet params = ParamSet::from_toml_file(args->config);
    for (const auto& s : args->sets) params.set_from_assignment(s);
    opt.out = args->out;
    throw Exit{start_run(std::move(params), opt)};
  });
}

}  // namespace shields::cli
