#pragma once
// The simulation a run starts with, built from its configuration: the one place that resolves
// run.start_from and the start Θ of protocol B. `shields run` (run/run.cpp) and the Python
// module (python/shields) both start their simulations here (and resume them with
// read_run_checkpoint, run/run_checkpoint.hpp).
#include <memory>

#include "shields/engine/simulation.hpp"
#include "shields/base/error.hpp"
#include "shields/model/params.hpp"
#include "shields/run/protocol.hpp"

namespace shields {

// A numerical blow-up throws NumericalError (base/error.hpp): exit status 4.
struct RunSetup {
  // The resolved configuration, what the run records (config.toml, its checkpoints): the given
  // one, and what a start state decides (system.n, width, large_fraction; a continued bed's
  // model.theta).
  ParamSet params;
  Simulation sim;
  // The run's protocol, made and checked from `params` (null where a RunSetup is made otherwise:
  // the run loop then makes it).
  std::unique_ptr<Protocol> protocol;
};

// Validates the configuration and builds the start state: run.start_from (a run directory, state
// file or checkpoint) or the random placement of docs/protocols.md §6.1; run.threads. The Model is
// made once, from the resolved configuration; `given` is not changed. Throws shields::Error.
RunSetup setup_run(const ParamSet& given);

// Throws NumericalError when the last step blew up.
void check_numerics(const Simulation& sim);

}  // namespace shields
