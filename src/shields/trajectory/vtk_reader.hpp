#pragma once
// Reads back the VTK series that VtkSeriesWriter writes (vtk_writer.hpp; docs/formats.md): the
// BASE.pvd collection and its ASCII .vtp frames, exactly as written, nothing more general.
#include <cstddef>
#include <filesystem>
#include <vector>

#include "shields/trajectory/frame.hpp"

namespace shields::trajectory {

// The .vtp files a BASE.pvd collection lists, in its order (shields::Error "PATH:LINE: ..." on a
// malformed entry).
std::vector<std::filesystem::path> vtk_series_files(const std::filesystem::path& pvd);

// One frame written by write_vtp: time, step, theta, width, x, y, vx, vy, diameter (2 radius),
// phi, id, and fx, fy and omega where written. Throws shields::Error "PATH:LINE: ..." on anything
// write_vtp does not write (a missing or unknown array, a wrong count, a bad number).
Frame read_vtp(const std::filesystem::path& path);

}  // namespace shields::trajectory
