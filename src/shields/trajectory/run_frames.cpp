#include "shields/trajectory/run_frames.hpp"

#include <algorithm>
#include <vector>

#include <fmt/format.h>

#include "shields/model/error.hpp"
#include "shields/trajectory/frame_csv.hpp"
#include "shields/trajectory/h5md.hpp"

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

}  // namespace

std::size_t run_frame_count(const fs::path& dir) {
  if (fs::exists(dir / "trajectory.h5"))
    return read_h5md(dir, [](const fs::path& f) { return h5md_frame_count(f); });
  return csv_frames(dir).size();
}

Frame read_run_frame(const fs::path& dir, std::size_t index) {
  if (fs::exists(dir / "trajectory.h5"))
    return read_h5md(dir, [&](const fs::path& f) { return read_h5md_frame(f, index); });
  const auto files = csv_frames(dir);
  if (index >= files.size())
    throw Error(fmt::format("'{}' has {} trajectory frames: no frame {}", dir.string(),
                            files.size(), index));
  return read_frame_csv(files[index]);
}

std::string no_frames_reason(const fs::path& dir) {
  std::error_code ec;
  if (fs::exists(dir / "trajectory.pvd", ec) || fs::is_directory(dir / "trajectory", ec))
    return "its trajectory is VTK (trajectory.pvd), which shields does not read back; use "
           "output.trajectory_format = \"h5md\" or \"csv\"";
  if (fs::exists(dir / "trajectory.dump", ec))
    return "its trajectory is a LAMMPS dump (trajectory.dump), which shields does not read back; "
           "use output.trajectory_format = \"h5md\" or \"csv\"";
  return "it has no trajectory: run it with output.trajectory_interval > 0 and "
         "trajectory_format h5md or csv";
}

}  // namespace shields::trajectory
