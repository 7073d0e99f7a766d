#pragma once
// Runs one simulation of a sweep as a child process `shields run ...` (posix_spawn), with its
// stdout and stderr appended to RUNDIR/stderr.log, and classifies how it ended.
#include <atomic>
#include <filesystem>
#include <mutex>
#include <set>
#include <string>
#include <sys/types.h>

#include "shields/sweep/report.hpp"

namespace shields::sweep {

// Files the sweep itself keeps in a run directory (the run writes the others).
inline constexpr const char* kRunConfigFile = "sweep-config.toml";
inline constexpr const char* kRunLogFile = "stderr.log";
inline constexpr const char* kRunPidFile = "sweep-run.pid";
// Files written by `shields run`.
inline constexpr const char* kSummaryFile = "summary.json";
inline constexpr const char* kCheckpointFile = "checkpoint.bin";

struct RunnerOptions {
  std::filesystem::path executable;  // the shields binary
  int threads_per_run = 1;           // OMP_NUM_THREADS of each run
  // The executable is this process's own: the runs start /proc/self/exe, the image this sweep
  // runs, so that a binary rebuilt (replaced) during a long sweep changes none of its runs.
  bool executable_is_self = false;
};

// The children in flight of one process, so that an interruption reaches them all.
class ChildRegistry {
 public:
  // Registers a child; called with spawn_mutex() held, after checking interrupted().
  bool add(pid_t pid);
  void remove(pid_t pid);
  // Stops new spawns and sends SIGTERM to every child (each writes a checkpoint and exits 3).
  void interrupt();
  bool interrupted() const { return interrupted_.load(); }
  // Serialises spawning with the interruption flag.
  std::mutex& spawn_mutex() { return mutex_; }

 private:
  std::mutex mutex_;
  std::set<pid_t> children_;
  std::atomic<bool> interrupted_{false};
};

// Executes one task to its end: reports Done with the summary if the run directory already holds
// a finished run, resumes from checkpoint.bin when there is one, starts fresh otherwise.
Report execute_task(const Task& task, const RunnerOptions& options, ChildRegistry& children,
                    const std::string& worker);

std::string host_name();

// The running executable (/proc/self/exe), absolute.
std::filesystem::path self_executable();

}  // namespace shields::sweep
