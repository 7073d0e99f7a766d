#pragma once
// Trajectory frames of a run (output.trajectory_interval, output.trajectory_format), written with the
// writers of src/shields/trajectory/; resumable at a checkpoint's step.
#include <filesystem>
#include <optional>
#include <memory>
#include <string>

#include "shields/engine/simulation.hpp"
#include "shields/io/checkpoint.hpp"
#include "shields/trajectory/frame.hpp"

namespace shields::io {

// The current state as a trajectory frame, grains in id order; `with_moment`: each grain's M^i
// (output.grain_stress, docs/model.md §5).
trajectory::Frame make_frame(Simulation& sim, bool with_forces, bool with_moment = false);

class TrajectoryOutput {
 public:
  TrajectoryOutput();
  ~TrajectoryOutput();
  // format: h5md (trajectory.h5), vtk (trajectory/*.vtp + trajectory.pvd), lammps (trajectory.dump),
  // csv (frames/frame_<step>.csv).
  // With `with_spin` (frictional runs) frames carry the grains' angular velocities; with
  // `with_moment` (output.grain_stress) their moment tensors M^i, where the format has them
  // (h5md, vtk: docs/trajectory-formats.md).
  void open(const std::filesystem::path& dir, const std::string& format, std::size_t n,
            double width, bool with_forces, bool with_spin = false, bool with_moment = false);
  // Continues after a checkpoint: keeps the frames up to and including `after_step` (and removes
  // later ones) and returns how many. With `expected` (the checkpoint's count), a trajectory that
  // keeps another number is refused (shields::Error) before anything is cut or removed.
  std::size_t open_append(const std::filesystem::path& dir, const std::string& format,
                          std::int64_t after_step, bool with_forces,
                          std::optional<std::size_t> expected = std::nullopt,
                          bool with_moment = false);
  void append(Simulation& sim);

  // What a checkpoint records of the trajectory so far, in `s` (the "outputs" section), so that a
  // resume can check it by size and content: a LAMMPS dump's size and FNV-1a checksum
  // (trajectory_bytes, trajectory_checksum; the bytes written since the last save are read back),
  // VTK and CSV frames' steps, sizes and checksums (trajectory_file_steps, _bytes, _checksums;
  // each frame file read back once). H5MD records nothing: its frames are counted.
  void save(io::CheckpointSection& s);
  // A resume's check, before open_append cuts or removes anything: every file `s` recorded is
  // there with its recorded bytes (the dump's first trajectory_bytes bytes; each frame file whole),
  // else shields::Error naming the file. A checkpoint without these keys (written before they
  // were recorded) is checked by its frame count only.
  void check_recorded(const std::filesystem::path& dir, const std::string& format,
                      const io::CheckpointSection& s);

 private:
  void open_new(const std::filesystem::path& dir, const std::string& format, std::size_t n,
                double width, bool with_forces, bool with_spin, bool with_moment);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace shields::io
