// `shields run CONFIG.toml [--set section.key=value ...] --out DIR` and `shields run --resume DIR`.
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "shields/cli/commands.hpp"
#include "shields/model/error.hpp"
#include "shields/protocols/registry.hpp"
#include "shields/protocols/run.hpp"

namespace shields::cli {

void add_run_command(CLI::App& app) {
  struct Args {
    std::string config, resume, out;
    std::vector<std::string> sets;
    bool force = false, quiet = false;
    std::int64_t stop_at_step = -1;
    double max_wall = 0;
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
  cmd->callback([args, cmd] {
    if (cmd->count("--stop-at-step") && args->stop_at_step < 1)
      throw Error(fmt::format("--stop-at-step {}: give a step >= 1", args->stop_at_step));
    if (cmd->count("--max-wall") && !(args->max_wall > 0 && std::isfinite(args->max_wall)))
      throw Error(fmt::format("--max-wall {}: give a positive number of seconds", args->max_wall));
    RunOptions opt;
    opt.quiet = args->quiet;
    opt.force = args->force;
    opt.stop_at_step = args->stop_at_step;
    opt.max_wall_seconds = args->max_wall;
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
