#include "shields/run/signals.hpp"

#include <atomic>
#include <csignal>

namespace shields {

namespace {
std::atomic<int> g_signal{0};
extern "C" void on_signal(int s) { g_signal.store(s); }
}  // namespace

void clear_stop_signal() { g_signal.store(0); }

void install_stop_signals() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGHUP, on_signal);  // a closed terminal or ssh session: checkpoint, exit 129
}

int stop_signal() { return g_signal.load(); }

}  // namespace shields
