#pragma once
// The progress of `shields run` on stderr, off with --quiet: one line rewritten in place on a
// terminal; elsewhere (a batch job's log) a log line every `log_interval` wall seconds, as
// LAMMPS's thermo output, after a header naming the columns (README "Using it").
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "shields/engine/simulation.hpp"
#include "shields/run/run.hpp"

namespace shields {

class Progress {
 public:
  // Nothing unless `enabled`; log lines only where stderr is not a terminal and log_interval > 0.
  Progress(bool enabled, double log_interval);
  // Wall seconds between calls of show that the run loop should make.
  double interval() const { return mode_ == Mode::log ? log_interval_ : 0.5; }
  // `t_max` > 0: also the most time left if the run goes on to t_max at the rate so far.
  // `logged`: what the run logs beyond its default columns at the last time-series row
  // (RunOutputs::logged_values), columns at the end of the log line (those it has already once).
  void show(const Simulation& sim, double elapsed, std::int64_t steps, double t_max,
            const std::vector<LoggedValue>& logged = {});
  void clear();

 private:
  enum class Mode { off, terminal, log };
  Mode mode_ = Mode::off;
  double log_interval_ = 0;
  bool header_written_ = false;
};

}  // namespace shields
