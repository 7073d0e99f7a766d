#include "shields/protocols/run.hpp"

#include <fmt/format.h>

#include "shields/model/error.hpp"
#include "shields/protocols/run_checkpoint.hpp"
#include "shields/protocols/run_loop.hpp"
#include "shields/protocols/run_setup.hpp"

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

}  // namespace

int start_run(ParamSet params, const RunOptions& options) {
  // Everything is validated and loaded before the directory is touched.
  RunSetup setup = setup_run(std::move(params));
  prepare_directory(options.out, options.force);
  RunLoop run(std::move(setup.params), options, std::move(setup.sim));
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
