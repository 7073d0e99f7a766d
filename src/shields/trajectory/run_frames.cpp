#include "shields/trajectory/run_frames.hpp"

#include <algorithm>
#include <vector>

#include <fmt/format.h>

#include "shields/base/error.hpp"
#include "shields/trajectory/frame_csv.hpp"
#include "shields/trajectory/h5md.hpp"
#include "shields/trajectory/lammps_dump.hpp"
#include "shields/trajectory/vtk_reader.hpp"

namespace shields::trajectory {

namespace fs = std::filesystem;

namespace {

std::vector<fs::path> csv_frames(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  if (!fs::is_directory(dir / "frames", ec)) return files;
  for (const auto& e : fs::directory_iterator(dir / "frames"))
    if (e.path().extension() == ".csv") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

template <class Read>
auto read_h5md(const fs::path& dir, Read read) {
  try {
    return read(dir / "trajectory.h5");
  } catch (const Error& e) {
    std::error_code ec;
    if (fs::exists(dir / "checkpoint.bin", ec) && !fs::exists(dir / "summary.json", ec))
      throw Error(fmt::format("{} (the run in '{}' has not finished: is it still running? Its "
                              "trajectory.h5 cannot be read while it is written)",
                              e.what(), dir.string()));
    throw;
  }
}

// Where a run keeps its frames (output.trajectory_format; docs/formats.md).
enum class Source { h5md, csv, vtk, dump, none };

// A path that is there in any form: a file, a dangling link, a symlink loop, one that cannot be
// looked at (the reader then says what is wrong with it, rather than "no trajectory").
bool present(const fs::path& p) {
  std::error_code ec;
  return fs::symlink_status(p, ec).type() != fs::file_type::not_found;
}

Source source_of(const fs::path& dir) {
  if (present(dir / "trajectory.h5")) return Source::h5md;
  if (!csv_frames(dir).empty()) return Source::csv;
  if (present(dir / "trajectory" / "frame.pvd")) return Source::vtk;
  if (present(dir / "trajectory.dump")) return Source::dump;
  return Source::none;
}

}  // namespace

std::size_t any_frame_count(const fs::path& dir) {
  switch (source_of(dir)) {
    case Source::h5md: return read_h5md(dir, [](const fs::path& f) { return h5md_frame_count(f); });
    case Source::csv: return csv_frames(dir).size();
    case Source::vtk: return vtk_series_files(dir / "trajectory" / "frame.pvd").size();
    case Source::dump: return lammps_dump_frame_count(dir / "trajectory.dump");
    case Source::none: break;
  }
  return 0;
}

namespace {

Frame read_any_frame(const fs::path& dir, std::size_t index, Source source) {
  if (source == Source::h5md)
    return read_h5md(dir, [&](const fs::path& f) { return read_h5md_frame(f, index); });
  if (source == Source::dump) return read_lammps_dump_frame(dir / "trajectory.dump", index);
  const auto files = source == Source::vtk ? vtk_series_files(dir / "trajectory" / "frame.pvd")
                                           : csv_frames(dir);
  if (index >= files.size())
    throw Error(fmt::format("'{}' has {} trajectory frames: no frame {}", dir.string(),
                            files.size(), index));
  return source == Source::vtk ? read_vtp(files[index]) : read_frame_csv(files[index]);
}

}  // namespace

Frame read_any_frame(const fs::path& dir, std::size_t index) {
  return read_any_frame(dir, index, source_of(dir));
}

std::string no_frames_reason(const fs::path& dir) {
  return "it has no trajectory: run it with output.trajectory_interval > 0";
}

}  // namespace shields::trajectory
