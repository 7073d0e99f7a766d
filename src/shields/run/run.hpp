#pragma once
// One run of a protocol (fixed Θ, A: cessation, B: onset) from a configuration to a directory of
// results: config.toml, timeseries.csv, profiles.csv, events.csv (B), final_state.csv, summary.json.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "shields/base/error.hpp"
#include "shields/model/params.hpp"

namespace shields {

class Simulation;

// An operation during a run (an analyzer, a writer, a callback: the Python module's `operations`):
// called after every `every`-th step and after the last, it sees the bed and leaves it as it is,
// so the run's results are those of the same run without it; returning false stops the run as
// --stop-at-step does (a checkpoint, exit 3), to be resumed.
struct RunOperation {
  std::int64_t every = 1;
  std::function<bool(Simulation&)> call;
};

// What an updater may change between steps (docs/python.md, "Operations that act"): arrays in
// grain-id order, one value per grain (empty: unchanged).
struct StateChange {
  std::vector<double> x, y, vx, vy, omega;
  std::optional<double> theta;
};

// A run as its updaters see it: the bed, and the change they may make to it.
class RunContext {
 public:
  virtual ~RunContext() = default;
  virtual Simulation& sim() = 0;
  // Checked before anything changes (finite values, grains inside the box and not through the
  // wall or into each other, one value per grain, spins only with friction, Θ only where the
  // protocol takes a schedule): an OptionError naming the problem, and the bed as it was.
  // Otherwise the bed continues from the changed state as a checkpoint of it would (its contact
  // springs, fluid column and custom force kept).
  virtual void change_state(const StateChange& change) = 0;
};

// An updater (HOOMD's): called as an operation is (after every `every`-th step and after the
// last), it may change the bed through its RunContext. A run with updaters records them in
// config.toml and summary.json (`operations`) and resumes only with updaters of the same
// intervals given again.
struct RunUpdater {
  std::int64_t every = 1;
  std::function<bool(RunContext&)> call;
};

// A custom force on every grain, added to the contact + wall + gravity force of every step
// (docs/python.md, "Custom forces"). `refresh` gives (fx, fy), grain-id order, before the first
// step and after every `every`-th step (0: once, a constant force, `array`). The force in effect
// is kept in checkpoints; a resumed run needs a force of the same kind and interval again (an
// array: the same values).
struct CustomForce {
  std::int64_t every = 0;
  bool array = false;  // a constant array (else a callable)
  std::function<std::pair<std::vector<double>, std::vector<double>>(Simulation&)> refresh;
};

// A quantity of the caller's own logged with the run (the Python module's `log`, docs/python.md):
// evaluated at every row of timeseries.csv (a column after the configured ones, named `name`), its
// last value in summary.json's `logged` and the batch log line. A resumed run needs the same
// names again (its checkpoint records them).
struct LoggedQuantity {
  std::string name;
  std::function<double(Simulation&)> value;
};

// A logged value at a row of timeseries.csv (run/run_outputs.hpp, logged_values): `count` for
// whole numbers (steps, contacts), written as integers.
struct LoggedValue {
  std::string name;
  double value;
  bool count = false;
};

struct RunOptions {
  std::filesystem::path out;
  bool quiet = false;
  // Where stderr is not a terminal: a log line every this many wall seconds (0: none).
  double log_interval = 60;
  bool force = false;                // allow writing into a non-empty directory
  // Checkpoint and stop at this step (tests, job time limits): >= 1, after a resumed checkpoint.
  std::optional<std::int64_t> stop_at_step;
  // Checkpoint and stop after this much wall time: > 0, finite.
  std::optional<double> max_wall_seconds;
  bool throw_numerical = false;      // a blow-up throws NumericalError instead of returning 4
  // `out` is a temporary directory its caller removes afterwards (the Python module's
  // Simulation.run(out=None)): a stopped run says so instead of how to resume it.
  bool temporary_out = false;
  std::vector<RunOperation> operations;
  std::vector<LoggedQuantity> logged;
  std::vector<RunUpdater> updaters;
  std::optional<CustomForce> custom_force;
  // A Θ(t) schedule given as a function (the Python module's `schedule`): called after every
  // `schedule_every`-th step, before the outputs of that step; a value sets Θ from the next step.
  // Only with run.protocol = "fixed" or "schedule" (A's Θ is fixed, B ramps its own). Not kept
  // in checkpoints: a resumed run needs it again.
  std::function<std::optional<double>(Simulation&)> theta_schedule;
  std::int64_t schedule_every = 1;
  // Called from the run loop's poll, at most every 0.1 and at least about every wall second: a
  // signal number stops the run as that signal would (a checkpoint, exit 128 + N), 0 goes on.
  // The Python module's: Python's own pending interrupts (PyErr_CheckSignals, with the GIL), so
  // that _thread.interrupt_main() (an IDE's Ctrl-C) stops the run.
  std::function<int()> poll_interrupt;
  // Called with the engine an updater's change replaced (the bed goes on in a new one, as from a
  // checkpoint of the changed state): a caller whose views show the old engine's memory keeps it
  // there (the Python module's Simulation.run). Null: the old engine is freed.
  std::function<void(Simulation&&)> replaced;
};

// Exit statuses of `shields run`: exit_ok, exit_bad_input, ... in base/error.hpp.

// Refuses options out of range (OptionError, model/options.hpp); start_run and resume_run call it.
void check_run_options(const RunOptions& options);

// Starts a run. Validates everything before writing anything.
int start_run(ParamSet params, const RunOptions& options);
// Runs the protocol of `params` on a bed already in memory (the Python module's Simulation.run,
// docs/python.md): as start_run, with `sim` as the start state in place of setup_run's, which
// `params` must describe (system.n, the model). `sim` is left at the step where the run ended or
// stopped (also when it throws).
int run_simulation(ParamSet params, const RunOptions& options, Simulation& sim);
// Continues the run in options.out from its checkpoint.
int resume_run(const RunOptions& options);

}  // namespace shields
