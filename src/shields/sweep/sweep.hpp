#pragma once
// `shields sweep PLAN --out DIR`: run every run of a plan, on local worker threads (each runs one
// `shields run` process at a time) and, under mpirun, on every rank; rank 0 (or the local process)
// schedules dynamically and alone writes DIR/catalog.sqlite. See docs/sweep.md.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "shields/sweep/mpi.hpp"

namespace shields::sweep {

// Exit statuses of `shields sweep`.
inline constexpr int kSweepComplete = 0;     // every run is done (or skipped by its `when`)
inline constexpr int kSweepInterrupted = 3;  // stopped by a signal; run it again to resume
inline constexpr int kSweepSomeFailed = 4;   // every run ended, some failed

struct SweepOptions {
  std::filesystem::path plan;
  std::filesystem::path out;
  // Runs at a time on this process (rank), 1 to max_jobs (model/options.hpp); none: all cores (MPI:
  // 1 per rank). Never more than the plan has runs.
  std::optional<std::int64_t> jobs;
  int threads_per_run = 1;   // OMP_NUM_THREADS of each run
  bool retry_failed = false; // run failed and skipped runs again
  bool quiet = false;        // no progress lines
  double progress_interval = 5.0;  // seconds between progress lines (also one per finished run
                                   // when runs finish less often)
  std::filesystem::path executable;  // the shields binary to run; empty: this executable
  MpiMode mpi = MpiMode::Auto;
  std::string command_line;  // recorded in the sessions table
  // Called by the coordinator at most every 0.1 s: a signal number stops the sweep as that signal
  // would (its runs checkpoint), 0 goes on. The Python module's: Python's pending interrupts
  // (_thread.interrupt_main()), run/run.hpp RunOptions::poll_interrupt.
  std::function<int()> poll_interrupt;
};

// Refuses options out of range (OptionError, model/options.hpp); run_sweep calls it.
void check_sweep_options(const SweepOptions& options);

// Runs the sweep; returns one of the exit statuses above. A bad plan, a changed plan on an
// existing DIR or a locked DIR throws shields::Error on rank 0 before any run starts (worker ranks
// then return 2).
int run_sweep(const SweepOptions& options);

// Cores available to this process (sched_getaffinity), at least 1.
int available_cores();

}  // namespace shields::sweep
