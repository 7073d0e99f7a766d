#pragma once
// LAMMPS-style text dump (one file, frames appended), readable by OVITO and LAMMPS tools.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <fstream>

#include "shields/trajectory/frame.hpp"

namespace shields::trajectory {

// Each frame is
//   ITEM: TIMESTEP / step / ITEM: NUMBER OF ATOMS / n / ITEM: BOX BOUNDS pp ff pp /
//   0 W / ylo yhi / -0.5 0.5 / ITEM: ATOMS id type x y z vx vy vz radius phi / n rows
// with id = frame id + 1, type 1 small and 2 large (grain_types), z = vz = 0. Flushed per frame.
class LammpsDumpWriter {
 public:
  // Creates (or truncates) the file.
  void open(const std::filesystem::path& path);
  // Opens an existing dump to continue it: keeps the complete frames with TIMESTEP <= after_step,
  // cuts everything after them (later frames, a half-written last frame). Returns the number kept.
  // With `expected`, refuses (before cutting) a dump that keeps another number of frames.
  std::size_t open_append(const std::filesystem::path& path, std::int64_t after_step,
                          std::optional<std::size_t> expected = std::nullopt);
  void append(const Frame& frame);
  void close();
  bool is_open() const { return out_.is_open(); }

 private:
  std::filesystem::path path_;
  std::ofstream out_;
};

// Reads back a dump that LammpsDumpWriter wrote (docs/formats.md), exactly that layout: the
// number of complete frames, and frame `index` (id = dump id - 1; diameter = 2 radius; x, y, vx,
// vy, phi, omega where written; width from the x bounds). A dump holds neither the time nor Θ:
// the frame's time and theta are NaN (the Python module takes the time from the run's
// config.toml). Throws shields::Error "PATH: line N: ..." on anything the writer does not write.
std::size_t lammps_dump_frame_count(const std::filesystem::path& path);
Frame read_lammps_dump_frame(const std::filesystem::path& path, std::size_t index);

}  // namespace shields::trajectory
