#pragma once
// What the scheduler sends to a worker (a Task) and what comes back (a Report). Both travel as JSON
// between MPI ranks; locally they stay in memory.
#include <string>

namespace shields::sweep {

struct Task {
  std::string id;
  std::string run_dir;      // absolute
  std::string config_toml;  // the resolved configuration, written into the run directory
  std::string start_from;   // absolute run directory of the upstream run, or empty
};

enum class Outcome {
  Done,         // summary.json written: the protocol finished (whatever its status)
  Failed,       // bad input, numerical failure or crash: `error` says which
  Interrupted,  // stopped by a signal; resumable from its checkpoint (or restartable)
};

struct Report {
  std::string id;
  Outcome outcome = Outcome::Failed;
  int exit_code = -1;       // of the last attempt; -1 when nothing was spawned
  std::string error;        // for Failed (and a note for Interrupted)
  std::string summary;      // summary.json text, for Done
  double elapsed = 0;       // wall seconds spent by this attempt
  double cpu_seconds = 0;   // CPU seconds (user + system) of the processes it started
  int spawned = 0;          // processes started (0: already finished on disk)
  int resumed = 0;          // of which resumed from a checkpoint
  std::string host;
  std::string worker;
  std::string started_at;   // ISO 8601 UTC
  std::string finished_at;
};

std::string to_json(const Task& task);
Task task_from_json(const std::string& text);
std::string to_json(const Report& report);
Report report_from_json(const std::string& text);

const char* outcome_name(Outcome outcome);

// "2025-01-31T12:00:00Z"
std::string utc_now();

}  // namespace shields::sweep
