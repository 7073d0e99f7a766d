// SweepProgress: a sweep's progress lines on stderr, its counts and an estimate of the time left.
#pragma once
#include <array>
#include <chrono>
#include <cstddef>
#include <string>

#include "shields/sweep/graph.hpp"

namespace shields::sweep {

// ---- progress lines on stderr: counts and an estimate of the time left.
class SweepProgress {
 public:
  SweepProgress(bool quiet, double interval) : quiet_(quiet), interval_(interval) {}

  void finished_one(bool spawned) {
    if (spawned) ++finished_this_session_;
  }

  void print(const RunGraph& g, std::size_t running, bool force);

  void note(const std::string& text);

 private:
  using Clock = std::chrono::steady_clock;
  bool quiet_;
  double interval_;
  bool printed_ = false;
  std::size_t finished_this_session_ = 0;
  std::array<std::size_t, 4> last_counts_ = {0, 0, 0, 0};
  Clock::time_point start_ = Clock::now(), last_ = Clock::now();
};

}  // namespace shields::sweep
