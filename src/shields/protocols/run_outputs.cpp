#include "shields/protocols/run_outputs.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

#include <fmt/format.h>

#include "shields/io/binary.hpp"
#include "shields/io/state_file.hpp"
#include "shields/model/error.hpp"
#include "shields/protocols/observers.hpp"

namespace shields {

namespace fs = std::filesystem;

void write_whole_file(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
  if (!f) throw IoError(fmt::format("cannot write '{}' (disk full or no permission?)", p.string()));
}

Appender::~Appender() {
  if (f_) std::fclose(f_);
}

void Appender::open(const fs::path& p) { open_at(p, io::fnv1a64_basis); }

void Appender::open_at(const fs::path& p, std::uint64_t checksum) {
  if (f_) std::fclose(f_);
  f_ = std::fopen(p.string().c_str(), "ab");
  if (!f_) throw IoError(fmt::format("cannot open '{}' for writing", p.string()));
  hash_ = checksum;
}

void Appender::write(const std::string& s) {
  hash_ = io::fnv1a64(s.data(), s.size(), hash_);
  if (std::fwrite(s.data(), 1, s.size(), f_) != s.size()) throw IoError("write failed (disk full?)");
}

std::uint64_t Appender::flush_and_size() {
  if (std::fflush(f_) != 0) throw IoError("write failed (disk full?)");
  return static_cast<std::uint64_t>(std::ftell(f_));
}

namespace {

std::int64_t steps_for(double interval, double dt) {
  return interval > 0 ? std::max<std::int64_t>(1, std::llround(interval / dt)) : 0;
}

void truncate_or_create(const fs::path& p, std::uint64_t bytes) {
  std::error_code ec;
  if (!fs::exists(p, ec)) std::ofstream(p).close();
  fs::resize_file(p, bytes, ec);
  if (ec)
    throw IoError(fmt::format("cannot restore '{}' to its checkpointed size: {}", p.string(),
                            ec.message()));
}

// Refuses to resume onto an appended file that is not what the run wrote up to the checkpoint:
// shorter, missing, or with other bytes in its checkpointed prefix (another writer, an edit).
void check_prefix(const fs::path& p, std::uint64_t bytes, std::uint64_t checksum) {
  std::error_code ec;
  const auto size = fs::file_size(p, ec);
  if (ec)
    throw Error(fmt::format("cannot resume: '{}' is missing or unreadable, but the checkpoint "
                            "recorded {} bytes of it",
                            p.string(), bytes));
  if (size < bytes)
    throw Error(fmt::format("cannot resume: '{}' holds {} bytes, fewer than the {} the checkpoint "
                            "recorded (truncated after the checkpoint?)",
                            p.string(), size, bytes));
  std::ifstream in(p, std::ios::binary);
  std::vector<char> buf(1 << 16);
  std::uint64_t h = io::fnv1a64_basis, left = bytes;
  while (left > 0 && in) {
    const auto n = static_cast<std::streamsize>(std::min<std::uint64_t>(left, buf.size()));
    in.read(buf.data(), n);
    h = io::fnv1a64(buf.data(), static_cast<std::size_t>(in.gcount()), h);
    left -= static_cast<std::uint64_t>(in.gcount());
  }
  if (left > 0 || h != checksum)
    throw Error(fmt::format("cannot resume: the first {} bytes of '{}' are not what the run wrote "
                            "before its checkpoint (checksum differs): the file was changed",
                            bytes, p.string()));
}

}  // namespace

RunOutputs::RunOutputs(const ParamSet& params, fs::path dir, const Model& model)
    : dir_(std::move(dir)) {
  ts_every_ = steps_for(params.real("output.timeseries_interval"), model.dt);
  profile_every_ = steps_for(params.real("output.profile_interval"), model.dt);
  trajectory_every_ = steps_for(params.real("output.trajectory_interval"), model.dt);
  profile_times_ = params.real_list("output.profile_times");
  std::sort(profile_times_.begin(), profile_times_.end());
  bin_ = params.real("output.profile_bin");
  trajectory_format_ = params.string("output.trajectory_format");
  trajectory_forces_ = params.boolean("output.trajectory_forces");
}

void RunOutputs::start(Simulation& sim) {
  for (const char* f : {"timeseries.csv", "profiles.csv"}) truncate_or_create(dir_ / f, 0);
  ts_.open(dir_ / "timeseries.csv");
  profiles_.open(dir_ / "profiles.csv");
  // Frictional runs add the rotational kinetic energy (docs/formats.md).
  // The coupled fluid adds the transport rate q and q* (docs/formats.md).
  ts_.write(std::string("t,theta,mean_vx,a_max,max_speed,kinetic_energy,contacts,surface_height") +
            (sim.model().frictional() ? ",rotational_energy" : "") +
            (sim.model().coupled_fluid() ? ",q,q_star\n" : "\n"));
  if (trajectory_every_)
    trajectory_.open(dir_, trajectory_format_, sim.state().size(), sim.state().width,
                     trajectory_forces_, sim.model().frictional());
  after_step(sim, false);
}

void RunOutputs::restore(const io::Checkpoint& c, std::int64_t step) {
  const io::CheckpointSection& s = c.section("outputs");
  struct Appended {
    Appender& file;
    const char* name;
    std::uint64_t bytes, checksum;
  };
  Appended files[] = {{ts_, "timeseries", 0, 0}, {profiles_, "profiles", 0, 0}};
  // Every file is checked before any is cut back.
  for (auto& f : files) {
    f.bytes = s.get<std::uint64_t>(std::string(f.name) + "_bytes");
    f.checksum = s.get<std::uint64_t>(std::string(f.name) + "_checksum");
    check_prefix(dir_ / (std::string(f.name) + ".csv"), f.bytes, f.checksum);
  }
  for (auto& f : files) {
    const fs::path p = dir_ / (std::string(f.name) + ".csv");
    truncate_or_create(p, f.bytes);
    f.file.open_at(p, f.checksum);
  }
  if (trajectory_every_) trajectory_.open_append(dir_, trajectory_format_, step, trajectory_forces_);
  profile_snapshots_ = s.get<std::int64_t>("profile_snapshots");
  next_profile_time_ = s.get<std::uint64_t>("next_profile_time");
}

void RunOutputs::save(io::Checkpoint& c) {
  io::CheckpointSection& s = c.section("outputs");
  s.put("timeseries_bytes", ts_.flush_and_size());
  s.put("timeseries_checksum", ts_.checksum());
  s.put("profiles_bytes", profiles_.flush_and_size());
  s.put("profiles_checksum", profiles_.checksum());
  s.put("profile_snapshots", profile_snapshots_);
  s.put<std::uint64_t>("next_profile_time", next_profile_time_);
}

void RunOutputs::after_step(Simulation& sim, bool ended) {
  const std::int64_t step = sim.step_count();
  if ((ts_every_ && step % ts_every_ == 0) || ended) timeseries_row(sim);
  bool due = profile_every_ && step % profile_every_ == 0;
  while (next_profile_time_ < profile_times_.size() &&
         sim.time() >= profile_times_[next_profile_time_] - 1e-12) {
    due = true;
    ++next_profile_time_;
  }
  if (due || ended) profile(sim);
  if (trajectory_every_ && (step % trajectory_every_ == 0 || ended) && last_frame_step_ != step) {
    last_frame_step_ = step;
    trajectory_.append(sim);
  }
}

void RunOutputs::timeseries_row(Simulation& sim) {
  if (last_ts_step_ == sim.step_count()) return;
  last_ts_step_ = sim.step_count();
  const auto& o = sim.observables();
  const double ys = surface_height(sim);
  require_finite({sim.time(), sim.model().theta, o.mean_vx, o.a_max, o.max_speed, o.kinetic_energy,
                  ys, o.rotational_energy},
                 [&] { return fmt::format("timeseries.csv (t = {}, step {})", sim.time(), sim.step_count()); });
  std::string row = fmt::format("{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{},{:.17g}",
                                sim.time(), sim.model().theta, o.mean_vx, o.a_max, o.max_speed,
                                o.kinetic_energy, o.contacts, ys);
  if (sim.model().frictional()) row += fmt::format(",{:.17g}", o.rotational_energy);
  if (sim.model().coupled_fluid()) {
    const double q = transport_rate(sim);
    const double q_star = dimensionless_transport_rate(sim.model(), q);
    require_finite({q, q_star}, [&] { return fmt::format("timeseries.csv (t = {})", sim.time()); });
    row += fmt::format(",{:.17g},{:.17g}", q, q_star);
  }
  row += "\n";
  ts_.write(row);
}

void RunOutputs::profile(Simulation& sim) {
  if (last_profile_step_ == sim.step_count()) return;
  last_profile_step_ = sim.step_count();
  const Profile p = measure_profile(sim, bin_);
  profiles_.write(profile_csv_rows(p, profile_snapshots_, profile_snapshots_ == 0));
  ++profile_snapshots_;
}

void RunOutputs::finish(Simulation& sim) {
  ts_.flush_and_size();
  profiles_.flush_and_size();
  io::write_state_csv(dir_ / "final_state.csv", sim.state(), sim.model(), sim.time());
}

}  // namespace shields
