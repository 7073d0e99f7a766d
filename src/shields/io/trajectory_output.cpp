#include "shields/io/trajectory_output.hpp"

#include <charconv>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "shields/io/binary.hpp"
#include "shields/base/error.hpp"
#include "shields/trajectory/frame_csv.hpp"
#include "shields/trajectory/h5md.hpp"
#include "shields/trajectory/lammps_dump.hpp"
#include "shields/trajectory/text_io.hpp"
#include "shields/trajectory/vtk_writer.hpp"
#include "shields/version.hpp"

namespace shields::io {

namespace fs = std::filesystem;

trajectory::Frame make_frame(Simulation& sim, bool with_forces, bool with_moment) {
  const auto& phi = sim.phi();
  const State& s = sim.state();
  const std::size_t n = s.size();
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[static_cast<std::size_t>(s.id[i])] = i;
  trajectory::Frame f;
  f.time = sim.time();
  f.theta = sim.theta();
  f.width = s.width;
  f.step = sim.step_count();
  f.id.resize(n);
  f.x.resize(n), f.y.resize(n), f.vx.resize(n), f.vy.resize(n), f.diameter.resize(n),
      f.phi.resize(n);
  if (with_forces) f.fx.resize(n), f.fy.resize(n);
  const bool spin = sim.model().frictional();
  if (spin) f.omega.resize(n);
  f.species.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = order[k];
    f.id[k] = s.id[i];
    f.x[k] = s.x[i];
    f.y[k] = s.y[i];
    f.vx[k] = s.vx[i];
    f.vy[k] = s.vy[i];
    f.diameter[k] = sim.model().species[s.species[i]].diameter;
    f.species[k] = s.species[i];
    f.phi[k] = phi[i];
    if (spin) f.omega[k] = s.omega[i];
    if (with_forces) {
      f.fx[k] = sim.force_x()[i];
      f.fy[k] = sim.force_y()[i];
    }
  }
  if (with_moment) {
    const std::vector<GrainMoment> m = sim.grain_moments();
    f.moment.resize(4 * n);
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t c = 0; c < 4; ++c) f.moment[4 * k + c] = m[order[k]][c];
  }
  return f;
}

namespace {

// A writer's failure while it writes (HDF5's included) is an I/O failure, exit 5 (README "Failure
// behaviour"): the input was checked before the run started.
template <class Write>
void as_io_failure(const fs::path& file, Write&& write) {
  try {
    write();
  } catch (const IoError&) {
    throw;
  } catch (const NumericalError&) {
    throw;
  } catch (const Error& e) {
    throw IoError(fmt::format("'{}': writing the trajectory failed (disk full or no permission?): {}",
                              file.string(), e.what()));
  }
}

fs::path trajectory_file(const fs::path& dir, const std::string& format) {
  if (format == "h5md") return dir / "trajectory.h5";
  if (format == "vtk") return dir / "trajectory";
  if (format == "lammps") return dir / "trajectory.dump";
  return dir / "frames";
}

}  // namespace

namespace {

// The checksum of what an H5MD frame holds that a resume keeps: its step, time, positions and
// velocities, bit for bit, continuing `h`.
std::uint64_t frame_digest(const trajectory::Frame& f, std::uint64_t h) {
  h = fnv1a64(&f.step, sizeof f.step, h);
  h = fnv1a64(&f.time, sizeof f.time, h);
  for (const std::vector<double>* v : {&f.x, &f.y, &f.vx, &f.vy})
    h = fnv1a64(v->data(), v->size() * sizeof(double), h);
  return h;
}

}  // namespace

struct TrajectoryOutput::Impl {
  std::string format;
  fs::path dir;
  bool forces = false;
  bool moment = false;  // output.grain_stress, in the formats that have it (h5md, vtk)
  trajectory::H5mdWriter h5md;
  trajectory::VtkSeriesWriter vtk;
  trajectory::LammpsDumpWriter dump;
  // What the checkpoints record (TrajectoryOutput::save): the dump's bytes hashed so far and their
  // checksum; the frame files' steps, sizes and checksums, and the steps written since the last save.
  std::uint64_t dump_bytes = 0, dump_checksum = fnv1a64_basis;
  // H5MD: the frames appended so far and the checksum of their values (frame_digest), read back
  // from the file on resume (an HDF5 file's bytes change as it grows, its values do not).
  std::uint64_t h5md_frames = 0, h5md_checksum = fnv1a64_basis;
  std::vector<std::int64_t> file_steps, pending_steps;
  std::vector<std::uint64_t> file_bytes, file_checksums;

  fs::path frame_file(std::int64_t step) const {
    if (format == "vtk") return dir / "trajectory" / fmt::format("frame_{:09d}.vtp", step);
    return dir / "frames" / fmt::format("frame_{:012d}.csv", step);
  }
};

TrajectoryOutput::TrajectoryOutput() : impl_(std::make_unique<Impl>()) {}
TrajectoryOutput::~TrajectoryOutput() = default;

void TrajectoryOutput::open(const fs::path& dir, const std::string& format, std::size_t n,
                            double width, bool with_forces, bool with_spin, bool with_moment) {
  impl_->format = format;
  impl_->dir = dir;
  impl_->forces = with_forces;
  impl_->moment = with_moment && (format == "h5md" || format == "vtk");
  if (format != "h5md" && format != "vtk" && format != "lammps" && format != "csv")
    throw Error(fmt::format("output.trajectory_format: unknown format '{}'", format));
  as_io_failure(trajectory_file(dir, format),
                [&] { open_new(dir, format, n, width, with_forces, with_spin, impl_->moment); });
}

void TrajectoryOutput::open_new(const fs::path& dir, const std::string& format, std::size_t n,
                                double width, bool with_forces, bool with_spin,
                                bool with_moment) {
  if (format == "h5md") {
    trajectory::H5mdProvenance who;
    who.creator_version = version;
    impl_->h5md.open(dir / "trajectory.h5", n, width, who, with_forces, with_spin, with_moment);
  } else if (format == "vtk") {
    impl_->vtk.open(dir / "trajectory", "frame");
  } else if (format == "lammps") {
    impl_->dump.open(dir / "trajectory.dump");
  } else {
    fs::create_directories(dir / "frames");
  }
}

std::size_t TrajectoryOutput::open_append(const fs::path& dir, const std::string& format,
                                          std::int64_t after_step, bool with_forces,
                                          std::optional<std::size_t> expected,
                                          bool with_moment) {
  impl_->format = format;
  impl_->dir = dir;
  impl_->forces = with_forces;
  impl_->moment = with_moment && (format == "h5md" || format == "vtk");
  if (format == "h5md") return impl_->h5md.open_append(dir / "trajectory.h5", after_step, expected);
  if (format == "vtk") return impl_->vtk.open_append(dir / "trajectory", "frame", after_step, expected);
  if (format == "lammps")
    return impl_->dump.open_append(dir / "trajectory.dump", after_step, expected);
  // CSV frames, one file per frame named for its step (docs/trajectory-formats.md).
  fs::create_directories(dir / "frames");
  std::size_t kept = 0;
  std::vector<fs::path> later;
  for (const auto& e : fs::directory_iterator(dir / "frames")) {
    const std::string name = e.path().filename().string();
    std::int64_t step = 0;
    const char* digits = name.c_str() + 6;
    const auto [end, ec] = std::from_chars(digits, name.c_str() + name.size(), step);
    if (name.rfind("frame_", 0) != 0 || ec != std::errc{} || std::string_view(end) != ".csv")
      continue;
    if (step <= after_step) ++kept;
    else later.push_back(e.path());
  }
  trajectory::detail::check_frames_kept(dir / "frames", kept, expected, after_step);
  for (const auto& p : later) fs::remove(p);
  return kept;
}

void TrajectoryOutput::append(Simulation& sim) {
  const trajectory::Frame f = make_frame(sim, impl_->forces, impl_->moment);
  as_io_failure(trajectory_file(impl_->dir, impl_->format), [&] {
    if (impl_->format == "h5md") {
      impl_->h5md.append(f);
      impl_->h5md_checksum = frame_digest(f, impl_->h5md_checksum);
      ++impl_->h5md_frames;
    }
    else if (impl_->format == "vtk") impl_->vtk.append(f);
    else if (impl_->format == "lammps") impl_->dump.append(f);
    else
      trajectory::write_frame_csv(impl_->frame_file(f.step), f);
  });
  if (impl_->format == "vtk" || impl_->format == "csv") impl_->pending_steps.push_back(f.step);
}

void TrajectoryOutput::save(io::CheckpointSection& s) {
  Impl& t = *impl_;
  auto unreadable = [](const fs::path& p) {
    throw IoError(fmt::format("'{}': cannot read back the trajectory to record its checksum",
                              p.string()));
  };
  if (t.format == "h5md") {
    s.put("trajectory_h5md_frames", t.h5md_frames);
    s.put("trajectory_h5md_checksum", t.h5md_checksum);
  } else if (t.format == "lammps") {
    const fs::path p = t.dir / "trajectory.dump";
    std::error_code ec;
    const std::uint64_t size = fs::file_size(p, ec);
    if (ec) unreadable(p);
    if (size > t.dump_bytes) {
      const auto h = fnv1a64_file(p, t.dump_bytes, size, t.dump_checksum);
      if (!h) unreadable(p);
      t.dump_bytes = size;
      t.dump_checksum = *h;
    }
    s.put("trajectory_bytes", t.dump_bytes);
    s.put("trajectory_checksum", t.dump_checksum);
  } else if (t.format == "vtk" || t.format == "csv") {
    for (const std::int64_t step : t.pending_steps) {
      const fs::path p = t.frame_file(step);
      std::error_code ec;
      const std::uint64_t size = fs::file_size(p, ec);
      const auto h = ec ? std::nullopt : fnv1a64_file(p, 0, size);
      if (!h) unreadable(p);
      t.file_steps.push_back(step);
      t.file_bytes.push_back(size);
      t.file_checksums.push_back(*h);
    }
    t.pending_steps.clear();
    s.put_vector("trajectory_file_steps", t.file_steps);
    s.put_vector("trajectory_file_bytes", t.file_bytes);
    s.put_vector("trajectory_file_checksums", t.file_checksums);
  }
}

void TrajectoryOutput::check_recorded(const fs::path& dir, const std::string& format,
                                      const io::CheckpointSection& s) {
  Impl& t = *impl_;
  t.format = format;
  t.dir = dir;
  if (format == "h5md" && s.has("trajectory_h5md_checksum")) {
    // Every frame the checkpoint counted, read back and hashed as it was written.
    t.h5md_frames = s.get<std::uint64_t>("trajectory_h5md_frames");
    t.h5md_checksum = s.get<std::uint64_t>("trajectory_h5md_checksum");
    const fs::path p = dir / "trajectory.h5";
    std::uint64_t h = fnv1a64_basis;
    std::size_t k = 0;
    try {
      const std::size_t have = trajectory::h5md_frame_count(p);
      if (have < t.h5md_frames)
        throw Error(fmt::format("it holds {} frames, the checkpoint recorded {}", have,
                                t.h5md_frames));
      for (; k < t.h5md_frames; ++k) h = frame_digest(trajectory::read_h5md_frame(p, k), h);
    } catch (const std::exception& e) {
      throw Error(fmt::format("cannot resume: the trajectory '{}' does not hold the {} frames the "
                              "run wrote before its checkpoint (at frame {}: {})",
                              p.string(), t.h5md_frames, k, e.what()));
    }
    if (h != t.h5md_checksum)
      throw Error(fmt::format("cannot resume: the trajectory '{}' is not what the run wrote before "
                              "its checkpoint (the values of its first {} frames differ): the file "
                              "was changed",
                              p.string(), t.h5md_frames));
  } else if (format == "lammps" && s.has("trajectory_bytes")) {
    t.dump_bytes = s.get<std::uint64_t>("trajectory_bytes");
    t.dump_checksum = s.get<std::uint64_t>("trajectory_checksum");
    check_file_prefix(dir / "trajectory.dump", t.dump_bytes, t.dump_checksum);
  } else if ((format == "vtk" || format == "csv") && s.has("trajectory_file_steps")) {
    t.file_steps = s.get_vector<std::int64_t>("trajectory_file_steps");
    t.file_bytes = s.get_vector<std::uint64_t>("trajectory_file_bytes");
    t.file_checksums = s.get_vector<std::uint64_t>("trajectory_file_checksums");
    if (t.file_bytes.size() != t.file_steps.size() || t.file_checksums.size() != t.file_steps.size())
      throw Error("the checkpoint's record of the trajectory frames is inconsistent (its steps, "
                  "sizes and checksums differ in number)");
    for (std::size_t k = 0; k < t.file_steps.size(); ++k) {
      const fs::path p = t.frame_file(t.file_steps[k]);
      std::error_code ec;
      const std::uint64_t size = fs::file_size(p, ec);
      if (ec)
        throw Error(fmt::format("cannot resume: the trajectory frame '{}' is missing or "
                                "unreadable, but the checkpoint recorded {} bytes of it",
                                p.string(), t.file_bytes[k]));
      const auto h = size == t.file_bytes[k] ? fnv1a64_file(p, 0, size) : std::nullopt;
      if (!h || *h != t.file_checksums[k])
        throw Error(fmt::format("cannot resume: the trajectory frame '{}' is not what the run "
                                "wrote before its checkpoint ({} bytes, the checkpoint recorded {}{}): "
                                "the file was changed",
                                p.string(), size, t.file_bytes[k],
                                size == t.file_bytes[k] ? " with another checksum" : ""));
    }
  }
}

}  // namespace shields::io
