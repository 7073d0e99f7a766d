#pragma once
// One snapshot of the bed, as the engine hands it to the trajectory writers and as the importers
// return it. Plain data, structure of arrays; all vectors have one entry per grain except fx, fy,
// which are either empty (no forces recorded) or full.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace shields::trajectory {

struct Frame {
  double time = 0.0;   // in tau_s
  double theta = 0.0;  // Shields number at this instant
  double width = 0.0;  // horizontal period W, in D_s
  std::int64_t step = 0;
  std::vector<std::int64_t> id;
  std::vector<double> x, y, vx, vy, diameter, phi, fx, fy;  // fx, fy may be empty
  std::vector<double> omega;  // angular velocity; empty for frictionless runs (no rotation)
  std::vector<std::int64_t> species;  // 0 small, 1 large; empty where not known (a CSV frame)
  // The force-moment tensor M^i of each grain (docs/model.md §5), four per grain in the order
  // xx, xy, yx, yy; empty unless written (output.grain_stress: H5MD and VTK frames).
  std::vector<double> moment;
};

// Number of grains (the length of x).
inline std::size_t grain_count(const Frame& frame) {
  return frame.x.size();
}

// True when the frame carries contact+fluid forces (fx, fy non-empty).
inline bool has_forces(const Frame& frame) {
  return !frame.fx.empty();
}

// True when the frame carries angular velocities (frictional runs).
inline bool has_spin(const Frame& frame) {
  return !frame.omega.empty();
}

// True when the frame carries the grains' moment tensors M^i (4 values per grain).
inline bool has_moment(const Frame& frame) {
  return !frame.moment.empty();
}

// The grain pressure p_i = -tr(M^i)/2 of grain k of a frame with moments (docs/model.md §5).
inline double grain_pressure(const Frame& frame, std::size_t k) {
  return -0.5 * (frame.moment[4 * k] + frame.moment[4 * k + 3]);
}

// Throws shields::Error (a std::runtime_error) when the arrays disagree in length, fx/fy are
// neither empty nor full, or the width is not positive. `context` prefixes the message.
void check_frame(const Frame& frame, const char* context);

// What every reader checks of a frame it read (H5MD, VTK .vtp, LAMMPS dump, CSV frames): what the
// writers guarantee, the same rules for every format. check_frame, and: finite positions,
// velocities, φ, forces and spins; finite positive diameters; species 0 or 1 where present; ids
// from 0 to max_frame_id, each once. Throws shields::Error "CONTEXT: frame at step S: grain K
// (id I): FIELD ...".
inline constexpr std::int64_t max_frame_id = std::int64_t{1} << 53;
void check_read_frame(const Frame& frame, const std::string& context);

// A frame of n grains with every array sized (zero-filled), ids 0..n-1, no forces.
Frame make_frame(std::size_t n, double width);

}  // namespace shields::trajectory
