#pragma once
// The files a run appends to while it runs (docs/formats.md): timeseries.csv, profiles.csv and the
// trajectory, with their bookkeeping in the checkpoint section "outputs"; and final_state.csv at
// the end.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "shields/engine/simulation.hpp"
#include "shields/io/checkpoint.hpp"
#include "shields/io/trajectory_output.hpp"
#include "shields/model/observables.hpp"
#include "shields/model/params.hpp"
#include "shields/run/run.hpp"
#include "shields/base/durable_file.hpp"

namespace shields {

// A file opened for appending, whose size and checksum (FNV-1a of every byte so far) can be
// taken at a checkpoint.
class Appender {
 public:
  Appender() = default;
  Appender(const Appender&) = delete;
  Appender& operator=(const Appender&) = delete;
  ~Appender();
  // Opens an empty (or new) file.
  void open(const std::filesystem::path& p);
  // Opens a file to continue it; `checksum` is that of what it holds.
  void open_at(const std::filesystem::path& p, std::uint64_t checksum);
  void write(const std::string& s);
  // Flushes and fsyncs (a checkpoint records only bytes that are on disk); the size in bytes.
  std::uint64_t flush_and_size();
  std::uint64_t checksum() const { return hash_; }

 private:
  std::FILE* f_ = nullptr;
  std::filesystem::path path_;
  std::uint64_t hash_ = 0;
};

// Output intervals of at least this many steps are never due after step 0 (no run is that long:
// Model::max_run_steps).
inline constexpr double max_interval_steps = 1e15;
// Refuses an output interval under half a step (more than one row per step) and
// output.timeseries_columns naming an unknown column; setup_run calls it.
void check_output_intervals(const ParamSet& params, double dt);

class RunOutputs {
 public:
  RunOutputs(const ParamSet& params, std::filesystem::path dir, const Model& model);
  // A fresh run: empty files with their headers, and the rows of the starting state.
  void start(Simulation& sim);
  // A resumed run: files cut back to their sizes at the checkpoint and reopened for appending.
  // Refused (shields::Error) when timeseries.csv's last checkpointed row is later than `time`.
  void restore(const io::Checkpoint& c, std::int64_t step, double time);
  void save(io::Checkpoint& c);
  // After every step: the rows due at this step (`ended`: the last rows, whatever the intervals).
  void after_step(Simulation& sim, bool ended);
  // At the end: flushes the appended files and writes final_state.csv.
  void finish(Simulation& sim);
  // Quantities of the caller's own (RunOptions::logged), columns after the configured ones;
  // given before start() or restore().
  void set_logged(const std::vector<LoggedQuantity>* logged) { logged_ = logged; }
  // What the run logs beyond its default columns, at the last row (NaN before a row of this
  // session): the columns output.timeseries_columns names itself, then the caller's own
  // quantities. summary.json's `logged` and the batch log line.
  std::vector<LoggedValue> logged_values() const;

 private:
  void timeseries_row(Simulation& sim);
  void profile(Simulation& sim);

  std::filesystem::path dir_;
  std::vector<const SeriesColumn*> columns_;  // of timeseries.csv (output.timeseries_columns)
  std::vector<const SeriesColumn*> named_;    // those it names itself (named_series_columns)
  const std::vector<LoggedQuantity>* logged_ = nullptr;
  std::vector<double> last_named_, last_logged_;  // at the last row (NaN: none yet)
  std::int64_t ts_every_ = 0, profile_every_ = 0, trajectory_every_ = 0;
  std::vector<double> profile_times_;
  double bin_ = 1;
  std::string trajectory_format_;
  bool trajectory_forces_ = false;
  bool grain_stress_ = false;  // output.grain_stress: M^i per grain in final_state.csv and frames
  std::size_t next_profile_time_ = 0;
  std::int64_t profile_snapshots_ = 0, last_ts_step_ = -1, last_profile_step_ = -1,
               last_frame_step_ = -1, trajectory_frames_ = 0;
  Appender ts_, profiles_;
  io::TrajectoryOutput trajectory_;
};

}  // namespace shields
