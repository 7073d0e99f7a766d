#include "shields/protocols/progress.hpp"

#include <unistd.h>

#include <cstdio>
#include <string>

#include <fmt/format.h>

namespace shields {

Progress::Progress(bool enabled) : on_(enabled && isatty(STDERR_FILENO)) {}

void Progress::show(const Simulation& sim, double elapsed, std::int64_t steps, double t_max) {
  if (!on_) return;
  const auto& o = sim.observables();
  std::string eta;
  if (t_max > 0 && steps > 0) {
    const double per_step = elapsed / static_cast<double>(steps);
    const double left = (t_max - sim.time()) / sim.model().dt * per_step;
    eta = fmt::format(" | at most {:.0f} s left", left);
  }
  std::fprintf(stderr, "\r t = %-10.4g Θ = %-8.4g v̄ = %-9.3g a_max = %-9.3g%s   ", sim.time(),
               sim.model().theta, o.mean_vx, o.a_max, eta.c_str());
  std::fflush(stderr);
}

void Progress::clear() {
  if (on_) std::fprintf(stderr, "\r%80s\r", "");
}

}  // namespace shields
