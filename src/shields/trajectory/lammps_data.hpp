#pragma once
// LAMMPS data files, atom_style sphere, for exporting and importing configurations.
// See docs/trajectory-formats.md for the exact layout.
#include <filesystem>
#include <vector>

#include "shields/trajectory/frame.hpp"

namespace shields::trajectory {

// LAMMPS atom type of each grain: 1 small, 2 large. A grain is large when its diameter exceeds
// the midpoint of the frame's smallest and largest diameters (all type 1 when monodisperse).
std::vector<int> grain_types(const Frame& frame);

// Writes a data file: title line carrying step, time and theta; box 0 W in x, the wall at ylo = 0;
// an 'Atoms # sphere' section (atom-ID = id + 1, type, diameter, density 4/pi, x, y, 0) and a
// 'Velocities' section (atom-ID vx vy 0 0 0 0). Numbers at full precision (%.17g).
void write_lammps_data(const std::filesystem::path& path, const Frame& frame);

// Reads a data file in atom_style sphere: header counts and 'xlo xhi' (width = xhi - xlo, x
// shifted by xlo, image flags applied, wrapped into [0, W)); the Atoms section
// (atom-ID atom-type diameter density x y z [ix iy iz]); the optional Velocities section
// (atom-ID vx vy vz [wx wy wz]); Masses is skipped. id = atom-ID - 1, phi = 0, no forces.
// step, time and theta come from the title line when write_lammps_data wrote it, else 0.
// Throws shields::Error "PATH:LINE: ..." on malformed input (missing header or section, wrong
// column count, non-numeric field, non-positive diameter, atom count mismatch, unknown atom-ID).
// With `atom_lines`, the file line of each atom's Atoms row, in frame order (for the messages of
// later checks).
Frame read_lammps_data(const std::filesystem::path& path, std::vector<int>* atom_lines = nullptr);

}  // namespace shields::trajectory
