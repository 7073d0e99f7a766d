#include "shields/io/trajectory_output.hpp"

#include <fmt/format.h>

#include "shields/model/error.hpp"
#include "shields/trajectory/frame_csv.hpp"
#include "shields/trajectory/h5md.hpp"
#include "shields/trajectory/lammps_dump.hpp"
#include "shields/trajectory/vtk_writer.hpp"
#include "shields/version.hpp"

namespace shields::io {

namespace fs = std::filesystem;

trajectory::Frame make_frame(Simulation& sim, bool with_forces) {
  const auto& phi = sim.phi();
  const State& s = sim.state();
  const std::size_t n = s.size();
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[static_cast<std::size_t>(s.id[i])] = i;
  trajectory::Frame f;
  f.time = sim.time();
  f.theta = sim.model().theta;
  f.width = s.width;
  f.step = sim.step_count();
  f.id.resize(n);
  f.x.resize(n), f.y.resize(n), f.vx.resize(n), f.vy.resize(n), f.diameter.resize(n),
      f.phi.resize(n);
  if (with_forces) f.fx.resize(n), f.fy.resize(n);
  const bool spin = sim.model().frictional();
  if (spin) f.omega.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = order[k];
    f.id[k] = s.id[i];
    f.x[k] = s.x[i];
    f.y[k] = s.y[i];
    f.vx[k] = s.vx[i];
    f.vy[k] = s.vy[i];
    f.diameter[k] = sim.model().species[s.species[i]].diameter;
    f.phi[k] = phi[i];
    if (spin) f.omega[k] = s.omega[i];
    if (with_forces) {
      f.fx[k] = sim.force_x()[i];
      f.fy[k] = sim.force_y()[i];
    }
  }
  return f;
}

struct TrajectoryOutput::Impl {
  std::string format;
  fs::path dir;
  bool forces = false;
  trajectory::H5mdWriter h5md;
  trajectory::VtkSeriesWriter vtk;
  trajectory::LammpsDumpWriter dump;
};

TrajectoryOutput::TrajectoryOutput() : impl_(std::make_unique<Impl>()) {}
TrajectoryOutput::~TrajectoryOutput() = default;

void TrajectoryOutput::open(const fs::path& dir, const std::string& format, std::size_t n,
                            double width, bool with_forces, bool with_spin) {
  impl_->format = format;
  impl_->dir = dir;
  impl_->forces = with_forces;
  if (format == "h5md") {
    trajectory::H5mdProvenance who;
    who.creator_version = version;
    impl_->h5md.open(dir / "trajectory.h5", n, width, who, with_forces, with_spin);
  } else if (format == "vtk") {
    impl_->vtk.open(dir / "trajectory", "frame");
  } else if (format == "lammps") {
    impl_->dump.open(dir / "trajectory.dump");
  } else if (format == "csv") {
    fs::create_directories(dir / "frames");
  } else {
    throw Error(fmt::format("output.trajectory_format: unknown format '{}'", format));
  }
}

void TrajectoryOutput::open_append(const fs::path& dir, const std::string& format,
                                   std::int64_t after_step, bool with_forces) {
  impl_->format = format;
  impl_->dir = dir;
  impl_->forces = with_forces;
  if (format == "h5md") {
    impl_->h5md.open_append(dir / "trajectory.h5", after_step);
  } else if (format == "vtk") {
    impl_->vtk.open_append(dir / "trajectory", "frame", after_step);
  } else if (format == "lammps") {
    impl_->dump.open_append(dir / "trajectory.dump", after_step);
  } else {
    fs::create_directories(dir / "frames");
  }
}

void TrajectoryOutput::append(Simulation& sim) {
  const trajectory::Frame f = make_frame(sim, impl_->forces);
  if (impl_->format == "h5md") impl_->h5md.append(f);
  else if (impl_->format == "vtk") impl_->vtk.append(f);
  else if (impl_->format == "lammps") impl_->dump.append(f);
  else trajectory::write_frame_csv(impl_->dir / "frames" / fmt::format("frame_{:012d}.csv", f.step), f);
}

}  // namespace shields::io
