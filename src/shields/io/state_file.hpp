#pragma once
// Grain configurations as CSV: written at the end of every run (final_state.csv) and read back as a
// start state (run.start_from). Comment lines carry width, Θ and time; the header names the columns.
#include <filesystem>
#include <optional>

#include "shields/engine/simulation.hpp"
#include "shields/engine/state.hpp"
#include "shields/model/model.hpp"

namespace shields::io {

struct LoadedState {
  State state;                  // width may be 0 if the file does not say (then use the config)
  std::optional<double> theta;  // Θ of the run that produced it, when known
  std::optional<double> time;
  std::vector<int> lines;       // the file line of each grain, where the format has lines (CSV)
  std::string file;             // the file it was read from
};

// Columns id,species (0 small, 1 large),diameter,x,y,vx,vy, and omega in a frictional run; grains in
// id order; doubles in round-trip precision. The header's Θ is `theta`: a simulation's current Θ
// (Simulation::theta()), or the model's configured one in the overload without it.
// With `moments` (output.grain_stress: Simulation::grain_moments(), internal order like `state`),
// the columns moment_xx, moment_xy, moment_yx, moment_yy (M^i) and pressure (-tr(M^i)/2) follow
// (docs/formats.md); the reader ignores them.
void write_state_csv(const std::filesystem::path& path, const State& state, const Model& model,
                     double time, double theta, const std::vector<GrainMoment>* moments = nullptr);
inline void write_state_csv(const std::filesystem::path& path, const State& state,
                            const Model& model, double time) {
  write_state_csv(path, state, model, time, model.theta);
}

// Reads a state CSV (any column order; needs x, y, diameter; vx, vy, id optional). Species are
// inferred from diameters, which must equal 1 (small) or model.size_ratio (large).
LoadedState read_state_csv(const std::filesystem::path& path, double size_ratio);

// Reads a LAMMPS data file (atom_style sphere) written by shields or LAMMPS.
LoadedState read_lammps_state(const std::filesystem::path& path, double size_ratio);

// Resolves run.start_from: a run directory (its final_state.csv), a checkpoint (.bin), a LAMMPS
// data file (.data, .lmp), or a CSV.
LoadedState load_start_state(const std::string& start_from, double size_ratio);

// Refuses (shields::Error naming the file, the grain's id and line) a start state the engine cannot
// run: check_state (engine/state_check.hpp) with start_state_limits, which refuses a centre below
// the wall (y < 0), x outside [0, W], two grains at one position, an overlap deeper than half the
// contact distance, a duplicate id, a non-finite value. state.width must be set.
void check_start_state(const LoadedState& loaded, double size_ratio);

}  // namespace shields::io
