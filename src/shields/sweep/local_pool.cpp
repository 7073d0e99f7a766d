// LocalPool's threads: tasks handed to free threads, reports collected as they finish.
#include "shields/sweep/local_pool.hpp"

#include <fmt/format.h>

namespace shields::sweep {

LocalPool::LocalPool(int slots, const RunnerOptions& options, ChildRegistry& children,
                     const std::string& prefix)
    : options_(options), children_(children) {
  for (int k = 0; k < slots; ++k)
    threads_.emplace_back([this, name = fmt::format("{}.{}", prefix, k)] { work(name); });
}

LocalPool::~LocalPool() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  task_cv_.notify_all();
  for (auto& t : threads_) t.join();
}

void LocalPool::submit(Task task) {
  {
    std::lock_guard lock(mutex_);
    tasks_.push_back(std::move(task));
  }
  ++busy_;
  task_cv_.notify_one();
}

std::optional<Report> LocalPool::wait(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (done_.empty()) done_cv_.wait_for(lock, timeout, [this] { return !done_.empty(); });
  if (done_.empty()) return std::nullopt;
  Report r = std::move(done_.front());
  done_.pop_front();
  --busy_;
  return r;
}

void LocalPool::work(const std::string& name) {
  for (;;) {
    Task task;
    {
      std::unique_lock lock(mutex_);
      task_cv_.wait(lock, [this] { return stop_ || !tasks_.empty(); });
      if (tasks_.empty()) return;
      task = std::move(tasks_.front());
      tasks_.pop_front();
    }
    Report r = execute_task(task, options_, children_, name);
    {
      std::lock_guard lock(mutex_);
      done_.push_back(std::move(r));
    }
    done_cv_.notify_all();
  }
}

}  // namespace shields::sweep
