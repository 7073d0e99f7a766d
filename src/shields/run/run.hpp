#pragma once
// One run of a protocol (fixed Θ, A: cessation, B: onset) from a configuration to a directory of
// results: config.toml, timeseries.csv, profiles.csv, events.csv (B), final_state.csv, summary.json.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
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
  std::vector<RunOperation> operations;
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
