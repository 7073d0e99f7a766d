#pragma once
// H5MD 1.1 trajectory files (HDF5), written frame by frame and flushed after each frame, with a
// resumable append for restarted runs. Layout: docs/trajectory-formats.md.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <memory>
#include <string>

#include "shields/trajectory/frame.hpp"

namespace shields::trajectory {

// Who wrote the file: /h5md/author (name, optional email) and /h5md/creator (name, version).
struct H5mdProvenance {
  std::string author = "unknown";
  std::string email;  // omitted when empty
  std::string creator = "shields";
  std::string creator_version = "unknown";
};

class H5mdWriter {
 public:
  H5mdWriter();
  ~H5mdWriter();  // closes the file
  H5mdWriter(H5mdWriter&&) noexcept;
  H5mdWriter& operator=(H5mdWriter&&) noexcept;
  H5mdWriter(const H5mdWriter&) = delete;
  H5mdWriter& operator=(const H5mdWriter&) = delete;

  // Creates (or truncates) `path` for n grains in a box of period `width`. With `with_forces`,
  // every appended frame must carry fx, fy and a /particles/all/force element is written; with
  // `with_spin`, every frame carries omega, written to /particles/all/angular_velocity; with
  // `with_moment`, every frame carries the grains' M^i (/particles/all/moment and pressure).
  void open(const std::filesystem::path& path, std::size_t n, double width,
            const H5mdProvenance& provenance, bool with_forces = false, bool with_spin = false,
            bool with_moment = false);

  // Re-opens a file this class wrote, keeps the frames with step <= after_step (and, after a
  // crash, only frames complete in every element), discards the rest, and positions the writer
  // after them. n, width and the force and spin flags are taken from the file. Returns the frames
  // kept.
  // With `expected`, refuses (before cutting) a file that keeps another number of frames.
  std::size_t open_append(const std::filesystem::path& path, std::int64_t after_step,
                          std::optional<std::size_t> expected = std::nullopt);

  // Adds one frame to every element and flushes the file. The frame must match n, width and the
  // force flag given at open.
  void append(const Frame& frame);

  void close();
  bool is_open() const;
  std::size_t frame_count() const;

 private:
  struct State;
  static std::unique_ptr<State> open_existing(const std::filesystem::path& path,
                                              std::int64_t after_step, unsigned access);
  std::unique_ptr<State> state_;
};

// Reading back (for the CLI's render/convert paths and for tests).
std::size_t h5md_frame_count(const std::filesystem::path& path);
Frame read_h5md_frame(const std::filesystem::path& path, std::size_t index);

}  // namespace shields::trajectory
