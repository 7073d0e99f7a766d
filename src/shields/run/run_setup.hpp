#pragma once
// The simulation a run starts with, built from its configuration: the one place that resolves
// run.start_from and the start Θ of protocol B. `shields run` (run/run.cpp) and the Python
// module (python/shields) both start their simulations here (and resume them with
// read_run_checkpoint, run/run_checkpoint.hpp).
#include "shields/engine/simulation.hpp"
#include "shields/model/error.hpp"
#include "shields/model/params.hpp"

namespace shields {

// A numerical blow-up throws NumericalError (model/error.hpp): exit status 4.
struct RunSetup {
  ParamSet params;  // as given, plus what the start state sets (system.n, width, ...; model.theta)
  Simulation sim;
};

// Validates the configuration and builds the start state: run.start_from (a run directory, state
// file or checkpoint) or the random placement of docs/protocols.md §6.1; run.threads. Throws shields::Error.
RunSetup setup_run(ParamSet params);

// Throws NumericalError when the last step blew up.
void check_numerics(const Simulation& sim);

}  // namespace shields
