#pragma once
// VTK XML PolyData output for ParaView: one .vtp per frame plus a .pvd collection indexing them
// by time. See docs/trajectory-formats.md.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "shields/trajectory/frame.hpp"

namespace shields::trajectory {

// Writes one frame as ASCII PolyData: points (x, y, 0), one vertex cell per grain, point arrays
// radius, velocity (3 components), speed, phi, id, and force (3 components) when present; field
// data TimeValue, step, theta, width. Replaced atomically.
void write_vtp(const std::filesystem::path& path, const Frame& frame);

// A time series DIR/BASE_<step, 9 digits>.vtp with DIR/BASE.pvd rewritten (atomically) after
// every frame, so the collection is always a valid file listing complete frames.
class VtkSeriesWriter {
 public:
  // Starts a new series (creates the directory; an existing BASE.pvd is replaced).
  void open(const std::filesystem::path& directory, const std::string& basename);
  // Continues a series from its BASE.pvd: keeps the entries with step <= after_step, deletes the
  // .vtp files of the others. Returns the number of entries kept.
  // With `expected`, refuses (before deleting) a series that keeps another number of entries.
  std::size_t open_append(const std::filesystem::path& directory, const std::string& basename,
                          std::int64_t after_step,
                          std::optional<std::size_t> expected = std::nullopt);
  // Writes the frame's .vtp, then the updated .pvd; returns the .vtp path.
  std::filesystem::path append(const Frame& frame);
  void close();

  std::filesystem::path collection_path() const;
  std::filesystem::path frame_path(std::int64_t step) const;

 private:
  struct Entry {
    double time;
    std::int64_t step;
  };
  void write_collection() const;

  std::filesystem::path directory_;
  std::string basename_;
  std::vector<Entry> entries_;
  bool open_ = false;
};

}  // namespace shields::trajectory
