#pragma once
// The one-line progress display of `shields run` on a terminal (stderr), off with --quiet.
#include <cstdint>

#include "shields/engine/simulation.hpp"

namespace shields {

class Progress {
 public:
  // Shown only when `enabled` and stderr is a terminal.
  explicit Progress(bool enabled);
  // `t_max` > 0: also the most time left if the run goes on to t_max at the rate so far.
  void show(const Simulation& sim, double elapsed, std::int64_t steps, double t_max);
  void clear();

 private:
  bool on_ = false;
};

}  // namespace shields
