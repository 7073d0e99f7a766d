#pragma once
// SIGINT and SIGTERM during a run: recorded, so that the run loop checkpoints and stops at its next
// check (exit 128 + signal, the shell's convention).
namespace shields {

void install_stop_signals();  // clears any recorded signal
int stop_signal();            // the signal received since install_stop_signals(), or 0

}  // namespace shields
