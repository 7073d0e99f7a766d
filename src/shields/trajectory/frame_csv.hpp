#pragma once
// Frame CSV: the hand-off format between the C++ code and python/render.py, and the simplest
// way to import a configuration. See docs/trajectory-formats.md.
#include <filesystem>
#include <optional>

#include "shields/trajectory/frame.hpp"

namespace shields::trajectory {

// Writes '# key = value' metadata lines (step, time, theta, width), then the header
// id,x,y,vx,vy,diameter,phi (plus fx,fy when the frame has forces) and one row per grain, at full
// precision. The file is replaced atomically.
void write_frame_csv(const std::filesystem::path& path, const Frame& frame);

// Reads a CSV whose header names its columns, in any order: x, y, diameter are required; id, vx,
// vy, phi, fx, fy are optional (vx/vy and fx/fy in pairs). Lines starting with '#' are comments;
// '# step|time|theta|width = value' comments set the frame's metadata. `width`, when given,
// overrides the '# width' comment; one of the two is required. x is wrapped into [0, width).
// Missing ids become 0..n-1, missing vx, vy, phi become 0.
// Throws shields::Error "PATH:LINE: ..." on a missing header, unknown or duplicate column, wrong
// column count, non-numeric field, non-positive diameter, duplicate id, or no grains.
Frame read_frame_csv(const std::filesystem::path& path, std::optional<double> width = std::nullopt);

}  // namespace shields::trajectory
