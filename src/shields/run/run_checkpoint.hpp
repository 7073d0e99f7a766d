#pragma once
// checkpoint.bin of a run (io/checkpoint.hpp): the sections "run" and "state" (this unit),
// "outputs" (RunOutputs) and "protocol.<name>" (the protocol).
#include <filesystem>
#include <functional>
#include <string>

#include "shields/engine/simulation.hpp"
#include "shields/io/checkpoint.hpp"
#include "shields/model/params.hpp"
#include "shields/run/protocol.hpp"
#include "shields/run/run_outputs.hpp"

namespace shields {

// "protocol.<name>".
std::string protocol_section(const Protocol& protocol);

// The sections "run" and "state" alone: a Simulation's own checkpoint (the Python module's
// Simulation.checkpoint), which read_run_checkpoint reads back.
io::Checkpoint simulation_checkpoint(const ParamSet& params, const Simulation& sim,
                                     double wall_seconds);

// `neighbor_list_builds`: over the whole run, every session (key of the "run" section).
// `extra` (if given) adds its sections before the file is written (the run loop's "operations").
void write_run_checkpoint(const std::filesystem::path& path, const ParamSet& params,
                          const Simulation& sim, double wall_seconds,
                          std::int64_t neighbor_list_builds, RunOutputs& outputs,
                          const Protocol& protocol,
                          const std::function<void(io::Checkpoint&)>& extra = {});

// A checkpointed run, read back and checked against its own configuration.
struct CheckpointedRun {
  io::Checkpoint checkpoint;
  ParamSet params;
  Simulation sim;
  double wall_seconds = 0;
  std::int64_t neighbor_list_builds = 0;  // up to the checkpoint, every session
};
CheckpointedRun read_run_checkpoint(const std::filesystem::path& path);

}  // namespace shields
