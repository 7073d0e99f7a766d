#include "shields/protocols/run.hpp"

#include <cmath>

#include <fmt/format.h>

#include "shields/engine/placement.hpp"
#include "shields/engine/simulation.hpp"
#include "shields/io/state_file.hpp"
#include "shields/model/error.hpp"
#include "shields/protocols/run_checkpoint.hpp"
#include "shields/protocols/run_loop.hpp"

namespace shields {

namespace fs = std::filesystem;

namespace {

// Files a run owns in its directory (removed by --force, never anything else).
const char* const owned_files[] = {"config.toml",  "timeseries.csv", "profiles.csv",
                                   "events.csv",   "final_state.csv", "summary.json",
                                   "checkpoint.bin", "checkpoint.bin.tmp", "trajectory.h5",
                                   "trajectory.dump", "trajectory.pvd"};

void prepare_directory(const fs::path& out, bool force) {
  std::error_code ec;
  if (fs::exists(out, ec)) {
    if (!fs::is_directory(out, ec))
      throw Error(fmt::format("--out '{}' exists and is not a directory", out.string()));
    if (!fs::is_empty(out, ec)) {
      if (!force)
        throw Error(fmt::format("output directory '{}' is not empty: refusing to overwrite (use "
                                "--force to replace its results, or --resume to continue)",
                                out.string()));
      for (const char* f : owned_files) fs::remove(out / f, ec);
      for (const char* d : {"trajectory", "frames"}) fs::remove_all(out / d, ec);
    }
  }
  fs::create_directories(out, ec);
  if (ec) throw Error(fmt::format("cannot create '{}': {}", out.string(), ec.message()));
}

// The grains of run.start_from; sets system.n, system.width, system.large_fraction (and, for
// protocol B, model.theta) from them.
State start_state(ParamSet& params, const Model& model) {
  const std::string& start_from = params.string("run.start_from");
  const bool protocol_b = params.string("run.protocol") == "B";
  io::LoadedState loaded = io::load_start_state(start_from, model.size_ratio);
  if (loaded.state.width <= 0) loaded.state.width = model.width;
  std::int64_t n_large = 0;
  for (auto s : loaded.state.species) n_large += s;
  params.set("system.n", static_cast<std::int64_t>(loaded.state.size()), "run.start_from");
  params.set("system.width", loaded.state.width, "run.start_from");
  params.set("system.large_fraction",
             static_cast<double>(n_large) / static_cast<double>(loaded.state.size()),
             "run.start_from");
  if (protocol_b) {
    double theta0 = params.real("run.theta_start");
    if (theta0 <= 0) theta0 = loaded.theta.value_or(0.0);
    if (theta0 <= 0)
      throw Error("protocol B needs a start Θ > 0: the start state was made at Θ = 0; set "
                  "run.theta_start");
    params.set("model.theta", theta0, "run.theta_start");
  }
  // Positions into [0, W).
  for (auto& x : loaded.state.x) x -= loaded.state.width * std::floor(x / loaded.state.width);
  return std::move(loaded.state);
}

}  // namespace

int start_run(ParamSet params, const RunOptions& options) {
  // Everything is validated and loaded before the directory is touched.
  Model model = Model::from_params(params);
  State initial;
  if (params.string("run.protocol") == "B" && params.string("run.start_from").empty())
    throw Error("run.protocol = \"B\" needs run.start_from (a protocol-A run directory or a state file)");
  if (!params.string("run.start_from").empty()) {
    initial = start_state(params, model);
    model = Model::from_params(params);
  } else {
    initial = random_placement(model);
  }
  Simulation sim(model, std::move(initial));
  sim.set_threads(static_cast<int>(params.integer("run.threads")));
  prepare_directory(options.out, options.force);
  RunLoop run(std::move(params), options, std::move(sim));
  run.start();
  return run.execute();
}

int resume_run(const RunOptions& options) {
  const fs::path ckpt = options.out / "checkpoint.bin";
  std::error_code ec;
  if (fs::exists(options.out / "summary.json", ec))
    throw Error(fmt::format("'{}' holds a finished run (summary.json exists): nothing to resume",
                            options.out.string()));
  if (!fs::exists(ckpt, ec))
    throw Error(fmt::format("cannot resume '{}': no checkpoint.bin there", options.out.string()));
  CheckpointedRun c = read_run_checkpoint(ckpt);
  RunLoop run(std::move(c.params), options, std::move(c.sim));
  run.restore(c.checkpoint, c.wall_seconds);
  return run.execute();
}

}  // namespace shields
