// LocalPool: the worker threads of one sweep process, each running one task (one child) at a time.
#pragma once
#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "shields/sweep/report.hpp"
#include "shields/sweep/runner.hpp"

namespace shields::sweep {

// ---- worker threads of this process: each runs one task (one child process) at a time.
class LocalPool {
 public:
  LocalPool(int slots, const RunnerOptions& options, ChildRegistry& children,
            const std::string& prefix);
  ~LocalPool();
  int slots() const { return static_cast<int>(threads_.size()); }
  int busy() const { return busy_; }
  int free() const { return slots() - busy_; }

  void submit(Task task);

  // A finished task, waiting at most `timeout` for one.
  std::optional<Report> wait(std::chrono::milliseconds timeout);

 private:
  void work(const std::string& name);

  RunnerOptions options_;
  ChildRegistry& children_;
  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable task_cv_, done_cv_;
  std::deque<Task> tasks_;
  std::deque<Report> done_;
  bool stop_ = false;
  int busy_ = 0;  // touched by the owning thread only
};

}  // namespace shields::sweep
