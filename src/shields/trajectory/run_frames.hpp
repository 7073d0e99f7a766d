#pragma once
// The trajectory frames a run directory holds, in any format it writes (docs/formats.md):
// trajectory.h5 (H5MD), frames/*.csv, trajectory/frame.pvd (VTK) or trajectory.dump (LAMMPS).
// `shields render` and the Python module's Run.trajectory and read_trajectory read them here.
#include <cstddef>
#include <filesystem>
#include <string>

#include "shields/trajectory/frame.hpp"

namespace shields::trajectory {

// Why a run has no frames to read back.
std::string no_frames_reason(const std::filesystem::path& dir);

// The frame count and frame `index` (below it). A LAMMPS dump's frames have neither time nor Θ
// (NaN); a VTK series' frames are in its collection's order. Where trajectory.h5 cannot be read
// in a run that has not finished (a checkpoint, no summary.json), the error says the run may
// still be writing it.
std::size_t any_frame_count(const std::filesystem::path& dir);
Frame read_any_frame(const std::filesystem::path& dir, std::size_t index);

}  // namespace shields::trajectory
