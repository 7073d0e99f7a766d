#include "shields/run/run_outputs.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <limits>
#include <fstream>
#include <functional>

#include <fmt/format.h>

#include "shields/io/binary.hpp"
#include "shields/io/state_file.hpp"
#include "shields/base/error.hpp"
#include "shields/run/observers.hpp"

namespace shields {

namespace fs = std::filesystem;

Appender::~Appender() {
  if (f_) std::fclose(f_);
}

void Appender::open(const fs::path& p) { open_at(p, io::fnv1a64_basis); }

void Appender::open_at(const fs::path& p, std::uint64_t checksum) {
  if (f_) std::fclose(f_);
  f_ = nullptr;
  check_output_path(p);
  f_ = std::fopen(p.string().c_str(), "ab");
  if (!f_) throw_io_failure(p, "open for appending", errno);
  path_ = p;
  hash_ = checksum;
}

void Appender::write(const std::string& s) {
  hash_ = io::fnv1a64(s.data(), s.size(), hash_);
  if (std::fwrite(s.data(), 1, s.size(), f_) != s.size()) throw_io_failure(path_, "write", errno);
}

std::uint64_t Appender::flush_and_size() {
  sync_file(f_, path_);
  return static_cast<std::uint64_t>(std::ftell(f_));
}

namespace {

// An output interval in steps, computed without overflow: one longer than any run can be
// (max_interval_steps) is never due after step 0.
std::int64_t steps_for(double interval, double dt) {
  if (!(interval > 0)) return 0;
  const double steps = interval / dt;
  if (!(steps < max_interval_steps)) return std::numeric_limits<std::int64_t>::max();
  return std::max<std::int64_t>(1, std::llround(steps));
}

void truncate_or_create(const fs::path& p, std::uint64_t bytes) {
  std::error_code ec;
  check_output_path(p);
  if (!fs::exists(p, ec)) std::ofstream(p).close();
  fs::resize_file(p, bytes, ec);
  if (ec)
    throw IoError(fmt::format("cannot restore '{}' to its checkpointed size: {}", p.string(),
                            ec.message()));
}

// The checkpointed rows of timeseries.csv end at or before the checkpoint's time: a checkpoint
// whose step was changed would otherwise make the time column run backwards.
void check_last_row_time(const fs::path& p, std::uint64_t bytes, double time) {
  if (bytes == 0) return;
  std::ifstream in(p, std::ios::binary);
  const std::uint64_t from = bytes > 4096 ? bytes - 4096 : 0;
  in.seekg(static_cast<std::streamoff>(from));
  std::string tail(static_cast<std::size_t>(bytes - from), '\0');
  in.read(tail.data(), static_cast<std::streamsize>(tail.size()));
  if (!tail.empty() && tail.back() == '\n') tail.pop_back();
  const std::string last = tail.substr(tail.rfind('\n') == std::string::npos ? 0 : tail.rfind('\n') + 1);
  double t = 0;
  const auto [end, ec] = std::from_chars(last.data(), last.data() + last.size(), t);
  if (ec != std::errc{} || end == last.data()) return;  // the header: no row yet
  if (t > time + 1e-9 * std::max(1.0, std::abs(time)))
    throw Error(fmt::format("cannot resume: the checkpointed rows of '{}' end at t = {}, after the "
                            "checkpoint's own t = {}: the checkpoint's step does not belong to "
                            "these files",
                            p.string(), t, time));
}

}  // namespace

void check_output_intervals(const ParamSet& params, double dt) {
  for (const char* name :
       {"output.timeseries_interval", "output.profile_interval", "output.trajectory_interval"}) {
    const double interval = params.real(name);
    if (interval > 0 && interval / dt < 0.5)
      throw Error(fmt::format("{} = {} is shorter than half the time step dt = {:.6g}: a file gets "
                              "at most one row (frame) per step; give an interval >= dt",
                              name, interval, dt));
  }
  resolve_series_columns(params.string("output.timeseries_columns"), false, false);
}

RunOutputs::RunOutputs(const ParamSet& params, fs::path dir, const Model& model)
    : dir_(std::move(dir)),
      columns_(resolve_series_columns(params.string("output.timeseries_columns"),
                                      model.frictional(), model.coupled_fluid())),
      named_(named_series_columns(params.string("output.timeseries_columns"))),
      last_named_(named_.size(), std::numeric_limits<double>::quiet_NaN()) {
  ts_every_ = steps_for(params.real("output.timeseries_interval"), model.dt);
  profile_every_ = steps_for(params.real("output.profile_interval"), model.dt);
  trajectory_every_ = steps_for(params.real("output.trajectory_interval"), model.dt);
  profile_times_ = params.real_list("output.profile_times");
  std::sort(profile_times_.begin(), profile_times_.end());
  bin_ = params.real("output.profile_bin");
  trajectory_format_ = params.string("output.trajectory_format");
  trajectory_forces_ = params.boolean("output.trajectory_forces");
  grain_stress_ = params.boolean("output.grain_stress");
}

void RunOutputs::start(Simulation& sim) {
  for (const char* f : {"timeseries.csv", "profiles.csv"}) truncate_or_create(dir_ / f, 0);
  ts_.open(dir_ / "timeseries.csv");
  profiles_.open(dir_ / "profiles.csv");
  // The columns (model/observables.hpp, docs/formats.md): t, then the configured or default
  // ones, then the caller's own.
  std::string header;
  for (const SeriesColumn* c : columns_) {
    if (!header.empty()) header += ',';
    header += c->name;
  }
  if (logged_)
    for (const LoggedQuantity& q : *logged_) header += "," + q.name;
  ts_.write(header + "\n");
  if (trajectory_every_)
    trajectory_.open(dir_, trajectory_format_, sim.state().size(), sim.state().width,
                     trajectory_forces_, sim.model().frictional(), grain_stress_);
  after_step(sim, false);
}

void RunOutputs::restore(const io::Checkpoint& c, std::int64_t step, double time) {
  const io::CheckpointSection& s = c.section("outputs");
  struct Appended {
    Appender& file;
    const char* name;
    std::uint64_t bytes, checksum;
  };
  Appended files[] = {{ts_, "timeseries", 0, 0}, {profiles_, "profiles", 0, 0}};
  // The counters within what a run up to `step` can have written (at most a snapshot and a frame
  // per step, and the initial ones).
  const auto snapshots = s.get<std::int64_t>("profile_snapshots");
  const auto next_time = s.get<std::uint64_t>("next_profile_time");
  const auto frames = s.has("trajectory_frames") ? s.get<std::int64_t>("trajectory_frames") : 0;
  auto refuse = [&](const std::string& what, auto value, const std::string& range) {
    throw Error(fmt::format("checkpoint '{}' is unusable: its {} = {} is not {} (a run at step "
                            "{} cannot have written it)",
                            c.source, what, value, range, step));
  };
  if (snapshots < 0 || snapshots > step + 1)
    refuse("profile snapshot count", snapshots, fmt::format("0 to {}", step + 1));
  if (next_time > profile_times_.size())
    refuse("next output.profile_times index", next_time,
           fmt::format("0 to {} (the configuration's number of profile times)",
                       profile_times_.size()));
  if (frames < 0 || frames > step + 1)
    refuse("trajectory frame count", frames, fmt::format("0 to {}", step + 1));
  // Every file is checked before any is cut back.
  for (auto& f : files) {
    f.bytes = s.get<std::uint64_t>(std::string(f.name) + "_bytes");
    f.checksum = s.get<std::uint64_t>(std::string(f.name) + "_checksum");
    io::check_file_prefix(dir_ / (std::string(f.name) + ".csv"), f.bytes, f.checksum);
  }
  check_last_row_time(dir_ / "timeseries.csv", files[0].bytes, time);
  // The trajectory checks its files' recorded sizes and checksums, then its frames against the
  // checkpoint's count, before it cuts anything.
  if (trajectory_every_) {
    trajectory_.check_recorded(dir_, trajectory_format_, s);
    std::optional<std::size_t> expected;
    if (s.has("trajectory_frames")) expected = static_cast<std::size_t>(frames);
    trajectory_frames_ = static_cast<std::int64_t>(
        trajectory_.open_append(dir_, trajectory_format_, step, trajectory_forces_, expected,
                                grain_stress_));
  }
  for (auto& f : files) {
    const fs::path p = dir_ / (std::string(f.name) + ".csv");
    truncate_or_create(p, f.bytes);
    f.file.open_at(p, f.checksum);
  }
  profile_snapshots_ = snapshots;
  next_profile_time_ = next_time;
}

void RunOutputs::save(io::Checkpoint& c) {
  io::CheckpointSection& s = c.section("outputs");
  s.put("timeseries_bytes", ts_.flush_and_size());
  s.put("timeseries_checksum", ts_.checksum());
  s.put("profiles_bytes", profiles_.flush_and_size());
  s.put("profiles_checksum", profiles_.checksum());
  s.put("profile_snapshots", profile_snapshots_);
  s.put<std::uint64_t>("next_profile_time", next_profile_time_);
  s.put("trajectory_frames", trajectory_frames_);
  if (trajectory_every_) trajectory_.save(s);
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
    ++trajectory_frames_;
  }
}

namespace {

// The value of a time-series column now.
double series_number(const SeriesColumn& c, Simulation& sim) {
  switch (c.source) {
    case SeriesSource::time: return sim.time();
    case SeriesSource::theta: return sim.theta();
    case SeriesSource::step: return static_cast<double>(sim.step_count());
    case SeriesSource::observable:
      if (c.observable->count) return static_cast<double>(c.observable->count(sim.observables()));
      return c.observable->real(sim.observables());
    case SeriesSource::surface_height: return surface_height(sim);
    case SeriesSource::transport_rate: return transport_rate(sim);
    case SeriesSource::transport_rate_star:
      return dimensionless_transport_rate(sim.model(), transport_rate(sim));
    case SeriesSource::potential_energy: return sim.potential_energy();
    case SeriesSource::total_energy:
      return sim.observables().kinetic_energy + sim.observables().rotational_energy +
             sim.potential_energy();
  }
  return std::numeric_limits<double>::quiet_NaN();
}

// A column of whole numbers (steps, contacts), written as integers.
bool counts(const SeriesColumn& c) {
  return c.source == SeriesSource::step || (c.observable && c.observable->count);
}

// `v` of column `c` as its text in the row.
std::string series_text(const SeriesColumn& c, double v,
                        const std::function<std::string()>& where) {
  if (counts(c)) return fmt::format("{}", static_cast<std::int64_t>(v));
  require_finite({v}, where);
  return fmt::format("{:.17g}", v);
}

}  // namespace

void RunOutputs::timeseries_row(Simulation& sim) {
  if (last_ts_step_ == sim.step_count()) return;
  last_ts_step_ = sim.step_count();
  const std::function<std::string()> where = [&] {
    return fmt::format("timeseries.csv (t = {}, step {})", sim.time(), sim.step_count());
  };
  std::string row;
  for (const SeriesColumn* c : columns_) {
    const double v = series_number(*c, sim);
    if (!row.empty()) row += ',';
    row += series_text(*c, v, where);
    const auto named = std::find(named_.begin(), named_.end(), c);
    if (named != named_.end()) last_named_[named - named_.begin()] = v;
  }
  if (logged_) {
    last_logged_.clear();
    for (const LoggedQuantity& q : *logged_) {
      const double v = q.value(sim);
      require_finite({v}, [&] { return fmt::format("{}: logged quantity '{}'", where(), q.name); });
      row += fmt::format(",{:.17g}", v);
      last_logged_.push_back(v);
    }
  }
  row += "\n";
  ts_.write(row);
}

std::vector<LoggedValue> RunOutputs::logged_values() const {
  std::vector<LoggedValue> out;
  for (std::size_t k = 0; k < named_.size(); ++k)
    out.push_back({named_[k]->name, last_named_[k], counts(*named_[k])});
  if (logged_)
    for (std::size_t k = 0; k < logged_->size(); ++k)
      out.push_back({(*logged_)[k].name, k < last_logged_.size()
                                             ? last_logged_[k]
                                             : std::numeric_limits<double>::quiet_NaN()});
  return out;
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
  const std::vector<GrainMoment> moments = grain_stress_ ? sim.grain_moments()
                                                         : std::vector<GrainMoment>{};
  io::write_state_csv(dir_ / "final_state.csv", sim.state(), sim.model(), sim.time(), sim.theta(),
                      grain_stress_ ? &moments : nullptr);
}

}  // namespace shields
