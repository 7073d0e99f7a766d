#include "shields/run/progress.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>

#include <fmt/format.h>

namespace shields {

namespace {

// A logged column the log line has of its own (its fixed columns) is not shown twice.
bool on_the_line(const std::string& name) {
  for (const char* own : {"t", "theta", "mean_vx", "a_max", "step"})
    if (name == own) return true;
  return false;
}

}  // namespace

Progress::Progress(bool enabled, double log_interval) : log_interval_(log_interval) {
  if (!enabled) mode_ = Mode::off;
  else if (isatty(STDERR_FILENO)) mode_ = Mode::terminal;
  else if (log_interval > 0) mode_ = Mode::log;
}

void Progress::show(const Simulation& sim, double elapsed, std::int64_t steps, double t_max,
                    const std::vector<LoggedValue>& logged) {
  if (mode_ == Mode::off) return;
  const auto& o = sim.observables();
  if (mode_ == Mode::log) {
    if (!header_written_) {
      std::string names;
      for (const LoggedValue& q : logged)
        if (!on_the_line(q.name)) names += fmt::format(" {:>14}", q.name);
      std::fprintf(stderr, "# %12s %10s %12s %12s %12s %10s %14s%s\n", "t", "theta", "mean_vx",
                   "a_max", "step", "wall_s", "particle_steps/s", names.c_str());
    }
    header_written_ = true;
    const double rate = elapsed > 0 ? static_cast<double>(steps) * sim.model().n / elapsed : 0.0;
    std::string values;
    for (const LoggedValue& q : logged)
      if (!on_the_line(q.name))
        values += q.count && std::isfinite(q.value)
                      ? fmt::format(" {:>14}", static_cast<std::int64_t>(q.value))
                      : fmt::format(" {:>14.6g}", q.value);
    std::fprintf(stderr, "  %12.6g %10.6g %12.5g %12.5g %12lld %10.1f %14.4g%s\n", sim.time(),
                 sim.theta(), o.mean_vx, o.a_max, static_cast<long long>(sim.step_count()),
                 elapsed, rate, values.c_str());
    std::fflush(stderr);
    return;
  }
  std::string eta;
  if (t_max > 0 && steps > 0) {
    const double per_step = elapsed / static_cast<double>(steps);
    const double left = (t_max - sim.time()) / sim.model().dt * per_step;
    eta = fmt::format(" | at most {:.0f} s left", left);
  }
  std::fprintf(stderr, "\r t = %-10.4g Θ = %-8.4g v̄ = %-9.3g a_max = %-9.3g%s   ", sim.time(),
               sim.theta(), o.mean_vx, o.a_max, eta.c_str());
  std::fflush(stderr);
}

void Progress::clear() {
  if (mode_ == Mode::terminal) std::fprintf(stderr, "\r%80s\r", "");
}

}  // namespace shields
