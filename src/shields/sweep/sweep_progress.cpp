// SweepProgress's lines: a line when the counts change, a heartbeat, and the time left.
#include "shields/sweep/sweep_progress.hpp"

#include <algorithm>
#include <cstdio>

#include <fmt/format.h>

namespace shields::sweep {

namespace {

std::string clock_text(double seconds) {
  if (!(seconds >= 0) || seconds > 1e9) return "?";
  auto s = static_cast<long long>(seconds + 0.5);
  if (s >= 86400) return fmt::format("{}d{:02}:{:02}:{:02}", s / 86400, s % 86400 / 3600, s % 3600 / 60, s % 60);
  return fmt::format("{}:{:02}:{:02}", s / 3600, s % 3600 / 60, s % 60);
}

}  // namespace

void SweepProgress::print(const RunGraph& g, std::size_t running, bool force) {
  if (quiet_) return;
  const auto now = Clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  const std::size_t done = g.count(RunGraph::State::Done);
  const std::size_t failed = g.count(RunGraph::State::Failed);
  const std::size_t skipped = g.count(RunGraph::State::Skipped);
  const std::array<std::size_t, 4> counts = {done, failed, skipped, running};
  // A line when the counts change (at most one per interval), else a heartbeat every minute.
  if (printed_ && counts == last_counts_ && (force || since < std::max(interval_, 60.0))) return;
  if (!force && printed_ && since < interval_) return;
  last_ = now;
  last_counts_ = counts;
  printed_ = true;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const std::size_t left = g.size() - done - failed - skipped;
  std::string eta = "?";
  if (left == 0) eta = "0:00:00";
  else if (finished_this_session_ > 0)
    eta = clock_text(elapsed / static_cast<double>(finished_this_session_) *
                     static_cast<double>(left));
  std::fprintf(stderr,
               // "errored": a run that did not finish (catalog state failed), not a bed that
               // failed (protocol B's status).
               "sweep: %zu/%zu done, %zu errored, %zu skipped, %zu running, %zu to go; "
               "elapsed %s, left ~%s\n",
               done, g.size(), failed, skipped, running, left - std::min(left, running),
               clock_text(elapsed).c_str(), eta.c_str());
  std::fflush(stderr);
}

void SweepProgress::note(const std::string& text) {
  if (quiet_) return;
  std::fprintf(stderr, "sweep: %s\n", text.c_str());
  std::fflush(stderr);
}

}  // namespace shields::sweep
