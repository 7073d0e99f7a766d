#pragma once
// The bed state of a Simulation (docs/model.md, "The engine's parts"): what changes as the bed
// moves. The grains (positions, velocities, spins, species, ids, in the engine's internal order),
// the step count, the contact springs, and the per-grain fields at the current positions that the
// next half step reads (forces, torques, φ, the fluid velocity the drag sees, the drag's
// hindrance, |a|²). The force field (engine/force_field.hpp) says how they are computed; the
// back end (engine/backend.hpp) computes them.
#include <cstdint>
#include <vector>

#include "shields/engine/contact_history.hpp"
#include "shields/engine/state.hpp"

namespace shields {

struct BedState {
  State state;
  std::int64_t step = 0;
  ContactHistory history;  // tangential springs (friction), by list slot and by grain at the wall
  // Contact + wall + gravity force, torque (empty without friction), φ_i, u_i, the coupled
  // fluid's hindrance of the drag (1 unless hindered), |a_i|².
  std::vector<double> fx, fy, torque, phi, fluid_u, hindrance, accel2;
  // The turbulent fluctuation u'_i the drag sees (empty unless turbulence.fluctuations is on).
  std::vector<double> fluct_x, fluct_y;
};

}  // namespace shields
