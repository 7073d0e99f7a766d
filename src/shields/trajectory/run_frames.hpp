#pragma once
// The trajectory frames a run directory holds that shields reads back (docs/formats.md): its
// trajectory.h5 (H5MD) or its frames/*.csv, in time order. `shields render` and the Python
// module's Run.trajectory read them here.
#include <cstddef>
#include <filesystem>
#include <string>

#include "shields/trajectory/frame.hpp"

namespace shields::trajectory {

// Number of readable frames (0: none, or a format read back by other tools: see
// no_frames_reason). Where trajectory.h5 cannot be read in a run that has not finished (a
// checkpoint, no summary.json), the error says the run may still be writing it.
std::size_t run_frame_count(const std::filesystem::path& dir);
// Frame `index` (below run_frame_count).
Frame read_run_frame(const std::filesystem::path& dir, std::size_t index);
// Why a run has no frames to read back: none written, or written as VTK or a LAMMPS dump.
std::string no_frames_reason(const std::filesystem::path& dir);

// Every format a run writes (the Python module's read_trajectory): also trajectory/frame.pvd
// (VTK, vtk_reader.hpp) and trajectory.dump (LAMMPS, lammps_dump.hpp; its frames have neither
// time nor Θ: NaN). Frames of a VTK series are in its collection's order.
std::size_t any_frame_count(const std::filesystem::path& dir);
Frame read_any_frame(const std::filesystem::path& dir, std::size_t index);

}  // namespace shields::trajectory
