#pragma once
// SIGINT, SIGTERM and SIGHUP from the first instruction of `shields run` (setup included):
// recorded, so that the run stops at its next check: before the directory is touched (nothing
// written), or with a checkpoint (exit 128 + signal, the shell's convention).
namespace shields {

void install_stop_signals();  // keeps a signal already recorded
void clear_stop_signal();     // forgets it (a new run in the same process: Python)
int stop_signal();            // the signal recorded, or 0

}  // namespace shields
