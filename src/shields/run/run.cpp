#include "shields/run/run.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "shields/base/error.hpp"
#include "shields/model/observables.hpp"
#include "shields/model/options.hpp"
#include "shields/model/params.hpp"
#include "shields/base/durable_file.hpp"
#include "shields/run/run_checkpoint.hpp"
#include "shields/run/run_lock.hpp"
#include "shields/run/run_loop.hpp"
#include "shields/run/run_outputs.hpp"
#include "shields/run/run_setup.hpp"
#include "shields/run/signals.hpp"

namespace shields {

namespace fs = std::filesystem;

namespace {

// Files a run writes in its directory, by name: --force removes these and nothing else.
// (and their temporary files NAME.tmp: base/durable_file.hpp).
const char* const owned_files[] = {"config.toml",    "timeseries.csv",  "profiles.csv",
                                   "events.csv",     "final_state.csv", "summary.json",
                                   "checkpoint.bin", "trajectory.h5",   "trajectory.dump"};

bool digits(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// A trajectory file a run writes: frames/frame_<12 digits>.csv, trajectory/frame.pvd,
// trajectory/frame_<9 digits>.vtp (and their temporary files).
bool owned_trajectory_file(const std::string& dir, std::string name) {
  if (name.size() > 4 && name.compare(name.size() - 4, 4, ".tmp") == 0) name.resize(name.size() - 4);
  auto numbered = [&](const std::string& ext, std::size_t width) {
    return name.size() == 6 + width + ext.size() && name.compare(0, 6, "frame_") == 0 &&
           name.compare(name.size() - ext.size(), ext.size(), ext) == 0 &&
           digits(std::string_view(name).substr(6, width));
  };
  if (dir == "frames") return numbered(".csv", 12);
  return name == "frame.pvd" || numbered(".vtp", 9);
}

// Removes what an earlier run wrote in `out`, by name; anything else is left and named.
void remove_run_files(const fs::path& out, bool quiet) {
  std::error_code ec;
  for (const char* f : owned_files) {
    fs::remove(out / f, ec);
    fs::remove(out / (std::string(f) + ".tmp"), ec);
  }
  std::vector<std::string> foreign;
  for (const char* d : {"frames", "trajectory"}) {
    if (!fs::is_directory(out / d, ec)) continue;
    for (const auto& e : fs::directory_iterator(out / d, ec)) {
      if (e.is_regular_file(ec) && owned_trajectory_file(d, e.path().filename().string()))
        fs::remove(e.path(), ec);
      else
        foreign.push_back((fs::path(d) / e.path().filename()).string());
    }
    if (fs::is_empty(out / d, ec)) fs::remove(out / d, ec);
  }
  for (const auto& e : fs::directory_iterator(out, ec)) {
    const std::string name = e.path().filename().string();
    if (name != run_lock_file && name != "frames" && name != "trajectory") foreign.push_back(name);
  }
  if (!foreign.empty() && !quiet)
    std::fprintf(stderr, "shields: --force left %zu file(s) a run does not write in '%s' (first: %s)\n",
                 foreign.size(), out.c_str(), foreign.front().c_str());
}

// A run directory of a sweep (SWEEP/runs/ID, its run in SWEEP/catalog.sqlite) belongs to the sweep:
// the catalog records its outcome, which `shields run --force` would replace behind it (the
// catalog then lists the old point as done beside another run's results). Only the sweep's own
// runs (SHIELDS_SWEEP_RUN in their environment, sweep/runner.cpp) write there with --force.
void check_not_a_sweeps_run(const fs::path& out, const RunOptions& opt) {
  if (!opt.force) return;
  const char* marker = std::getenv("SHIELDS_SWEEP_RUN");
  if (marker && std::string_view(marker) == "1") return;
  std::error_code ec;
  const fs::path dir = fs::absolute(out, ec).lexically_normal();
  const fs::path runs = (dir.has_filename() ? dir : dir.parent_path()).parent_path();
  if (runs.filename() != "runs" || !fs::exists(runs.parent_path() / "catalog.sqlite", ec) ||
      !fs::exists(dir / "sweep-config.toml", ec))
    return;
  throw Error(fmt::format("--force: '{}' is a run of the sweep in '{}' (its catalog records this "
                          "run): replacing its results would leave the catalog describing "
                          "another run. Run it again through the sweep (shields sweep PLAN --out "
                          "{} --retry-failed for a failed run), or give another --out",
                          out.string(), runs.parent_path().string(),
                          runs.parent_path().string()));
}

// Creates `out` or checks that it may be written (empty but for the lock file, or --force), and
// locks it: the lock is taken before anything in it is removed.
std::unique_ptr<RunDirLock> prepare_directory(const fs::path& out, const RunOptions& opt) {
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec))
    throw Error(fmt::format("--out '{}' exists and is not a directory", out.string()));
  fs::create_directories(out, ec);
  if (ec) throw IoError(fmt::format("cannot create '{}': {}", out.string(), ec.message()));
  auto lock = std::make_unique<RunDirLock>(out, "shields run");
  bool empty = true;
  for (const auto& e : fs::directory_iterator(out, ec))
    if (e.path().filename() != run_lock_file) empty = false;
  if (!empty) {
    check_not_a_sweeps_run(out, opt);
    if (!opt.force)
      throw Error(fmt::format("output directory '{}' is not empty: refusing to overwrite (use "
                              "--force to replace its results, or --resume to continue)",
                              out.string()));
    remove_run_files(out, opt.quiet);
  }
  return lock;
}

// A resume continues the checkpoint's configuration (its "run" section holds the resolved
// configuration the run started with, which the run wrote as config.toml). config.toml must say
// the same: one that differs (an edit: Θ 0.3 -> 0.9) would otherwise be silently ignored and left
// beside results that disagree with it, so it is refused, naming the first parameter that
// differs; the edit is kept, nothing is written. One that is missing is restored from the
// checkpoint (returns true: written once every other check has passed). docs/formats.md.
bool check_resumed_config(const fs::path& out, const CheckpointedRun& c) {
  const fs::path file = out / "config.toml";
  std::error_code ec;
  if (fs::symlink_status(file, ec).type() == fs::file_type::not_found) return true;
  const std::string recorded = io::get_run(c.checkpoint).config_toml;
  const std::string text = read_input_file(file, "configuration");
  if (text == recorded) return false;
  std::string differs;
  try {
    const ParamSet now = ParamSet::from_toml_string(text, file.string());
    for (const auto& p : parameter_table())
      if (now.value(p.name()) != c.params.value(p.name())) {
        differs = fmt::format(": {} is {} there, {} in the checkpoint", p.name(),
                              format_value(now.value(p.name())),
                              format_value(c.params.value(p.name())));
        break;
      }
  } catch (const Error& e) {
    differs = fmt::format(": it is not a configuration ({})", e.what());
  }
  throw Error(fmt::format("cannot resume '{}': its config.toml is not the configuration the run "
                          "was started with (its checkpoint holds that one){}. A resumed run "
                          "continues the checkpoint's configuration: restore config.toml (or "
                          "delete it, and the resume writes it back), or start a new run with "
                          "the new configuration",
                          out.string(), differs.empty() ? " (it differs in its text)" : differs));
}

}  // namespace

void check_run_options(const RunOptions& options) {
  if (options.stop_at_step) check_stop_at_step(*options.stop_at_step);
  if (options.max_wall_seconds) check_max_wall(*options.max_wall_seconds);
  check_non_negative(options.log_interval, opt_log_interval);
  for (const auto& op : options.operations) check_operation_interval(op.every);
  for (const auto& u : options.updaters) check_operation_interval(u.every);
  if (options.theta_schedule) check_operation_interval(options.schedule_every);
  if (options.custom_force && !options.custom_force->array)
    check_operation_interval(options.custom_force->every, {"custom_force (every)", ""});
  // A logged quantity is a column of timeseries.csv: a name of its own (model/observables.hpp).
  for (std::size_t k = 0; k < options.logged.size(); ++k) {
    const std::string& name = options.logged[k].name;
    const bool word = !name.empty() && !std::isdigit(static_cast<unsigned char>(name[0])) &&
                      std::all_of(name.begin(), name.end(), [](char c) {
                        return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
                      });
    if (!word)
      throw OptionError(fmt::format("log: '{}' is not a column name (letters, digits and _, not "
                                    "starting with a digit)",
                                    name));
    for (const SeriesColumn& c : series_columns())
      if (c.name == name)
        throw OptionError(fmt::format("log: '{}' is a column of timeseries.csv already (choose it "
                                      "with output.timeseries_columns, or give another name)",
                                      name));
    for (std::size_t j = 0; j < k; ++j)
      if (options.logged[j].name == name)
        throw OptionError(fmt::format("log: '{}' is named twice", name));
  }
  if (options.out.empty()) throw OptionError("out (--out): give the run's directory");
}

// A schedule function sets Θ: only for the protocols whose row takes one (model/protocol_table.hpp).
void check_schedule_protocol(const ParamSet& params, const RunOptions& options) {
  const std::string& protocol = params.string("run.protocol");
  const ProtocolEntry* e = find_protocol(protocol);
  if (options.theta_schedule && !(e && e->takes_a_schedule))
    throw OptionError(fmt::format("{}: a Θ schedule needs run.protocol = \"fixed\" or "
                                  "\"schedule\", not \"{}\" (protocol {} sets Θ itself)",
                                  opt_schedule.text(), protocol, protocol));
}

// A signal during the setup, before the directory is touched: nothing written, exit 128 + N.
int signalled_in_setup() {
  const int sig = stop_signal();
  if (sig == 0) return 0;
  std::fprintf(stderr, "shields: stopped by signal %d during the setup; nothing written\n", sig);
  return exit_signalled(sig);
}

namespace {

// A fresh run in options.out, its options checked, of the bed `make_loop` gives the run loop:
// start_run and run_simulation.
template <class MakeLoop>
int run_fresh(const ParamSet& params, const RunOptions& options, MakeLoop make_loop) {
  check_schedule_protocol(params, options);
  if (const int rc = signalled_in_setup()) return rc;
  const auto lock = prepare_directory(options.out, options);
  RunLoop run = make_loop();
  run.start();
  return run.execute();
}

}  // namespace

int start_run(ParamSet params, const RunOptions& options) {
  install_stop_signals();
  check_run_options(options);
  // Everything is validated and loaded before the directory is touched.
  RunSetup setup = setup_run(params);
  return run_fresh(setup.params, options, [&] {
    return RunLoop(std::move(setup.params), options, std::move(setup.sim),
                   std::move(setup.protocol));
  });
}

int run_simulation(ParamSet params, const RunOptions& options, Simulation& sim) {
  install_stop_signals();
  check_run_options(options);
  // What setup_run checks of a configuration, before the directory is touched.
  check_output_intervals(params, sim.model().dt);
  auto protocol = make_protocol(params, sim.model());
  // The bed is at its own step and time already: a stop or an end before them is no run.
  if (options.stop_at_step && *options.stop_at_step <= sim.step_count())
    throw OptionError(fmt::format("{} = {}: the bed is at step {} already; give a later step",
                                  opt_stop_at_step.text(), *options.stop_at_step,
                                  sim.step_count()));
  if (protocol->bounded_by_t_max() && !(params.real("run.t_max") > sim.time()))
    throw Error(fmt::format("run.t_max = {} is not after the bed's time t = {:.6g} (step {}): the "
                            "run would end after one step; give a later run.t_max",
                            params.real("run.t_max"), sim.time(), sim.step_count()));
  return run_fresh(params, options, [&] {
    return RunLoop(std::move(params), options, sim, RunLoop::Borrowed{}, std::move(protocol));
  });
}

int resume_run(const RunOptions& options) {
  install_stop_signals();
  check_run_options(options);
  const fs::path ckpt = options.out / "checkpoint.bin";
  std::error_code ec;
  if (!fs::is_directory(options.out, ec))
    throw Error(fmt::format("cannot resume '{}': no such directory", options.out.string()));
  const RunDirLock lock(options.out, "shields run --resume");
  if (fs::exists(options.out / "summary.json", ec))
    throw Error(fmt::format("'{}' holds a finished run (summary.json exists): nothing to resume",
                            options.out.string()));
  if (!fs::exists(ckpt, ec))
    throw Error(fmt::format("cannot resume '{}': no checkpoint.bin there", options.out.string()));
  CheckpointedRun c = read_run_checkpoint(ckpt);
  check_schedule_protocol(c.params, options);
  if (const int rc = signalled_in_setup()) return rc;
  if (options.stop_at_step && *options.stop_at_step <= c.sim.step_count())
    throw OptionError(fmt::format("{} = {}: the checkpoint is at step {} already; give a later step",
                                  opt_stop_at_step.text(), *options.stop_at_step,
                                  c.sim.step_count()));
  const bool restore_config = check_resumed_config(options.out, c);
  const std::string config_text = io::get_run(c.checkpoint).config_toml;
  RunLoop run(std::move(c.params), options, std::move(c.sim));
  run.restore(c.checkpoint, c.wall_seconds, c.neighbor_list_builds);
  if (restore_config) write_file_durably(options.out / "config.toml", config_text);
  return run.execute();
}

}  // namespace shields
