#pragma once
// From sweep catalogs to the derived results of docs/analysis.md, written as tidy tables: the layer
// behind `shields analyze DIR...` (docs/analysis.md §6). It reads DIR/catalog.sqlite (table `runs`)
// and, for the done runs, their run directories (summary.json, events.csv, profiles.csv,
// timeseries.csv); every number it writes is computed from those files with the statistics of
// weibull.hpp, power_law.hpp, phase_boundary.hpp, effective_size.hpp and stats.hpp.
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "shields/model/protocol_table.hpp"

namespace shields::analysis {

// One done run of a sweep catalog, with what the analysis needs (NaN where the catalog has NULL).
struct RunRecord {
  std::string sweep;     // the sweep directory it came from
  std::string id;
  std::string step;
  std::string protocol;  // fixed | A | B
  std::string status;    // the protocol's status (A: stopped | mobile; B: failed | theta_max | t_max)
  std::string upstream;
  std::filesystem::path dir;  // the run directory (absolute or relative to the working directory)
  std::string reference_diameter;
  int replica = 0;
  std::int64_t seed = 0;
  std::int64_t n = 0;
  double width = 0, theta = 0, gamma = 0, b = 0, rep_factor = 1, t_max = 0;
  double ramp_fraction = 0, theta_start = 0;
  double t_stop = 0, theta_failure = 0, failure_depth = 0, mobilization_time = 0;
  double simulated_time = 0, reynolds = 0, wall_seconds = 0;
  // The coupled fluid (fluid_profile "mixing_length"): s and Ga, and gamma is the Γ derived from
  // them; 0 for the prescribed profile (and catalogs written before the coupled fluid).
  double density_ratio = 0, galileo = 0;
  // (column, value) of the parameters that define the measurement beyond the system's key
  // (grains, contacts, fluid, thresholds, t_max and the protocol's own settings), in one fixed
  // order: the runs of one system must agree in them (group_runs).
  std::vector<std::pair<std::string, std::string>> settings;

  // What the protocol's row says of the run (model/protocol_table.hpp): the analysis dispatches on
  // these, never on protocol names or status words.
  StudyRole role() const { return role_of(protocol); }
  RunOutcome outcome() const { return outcome_of(protocol, status); }
};

// The done runs of DIR/catalog.sqlite, in plan order. Throws std::runtime_error
// (message starting "read_catalog:") when the catalog cannot be read.
std::vector<RunRecord> read_catalog(const std::filesystem::path& sweep_dir);

struct SweepAnalysisOptions {
  std::size_t n_boot = 1000;   // bootstrap replicates of the Weibull fits
  std::uint64_t seed = 1;      // bootstrap seed
  double confidence = 0.95;    // of every interval
  std::size_t flow_times = 4;  // flow curves at t_max * k / flow_times, k = 1..flow_times
  double depth_bin = 1.0;      // bin width of the failure-depth histograms (D_s)
};

// What was written, for the caller's summary.
struct SweepAnalysisResult {
  std::size_t runs = 0;                     // done runs read
  std::vector<std::filesystem::path> files; // tables written
  std::vector<std::string> lines;           // a short human-readable summary
};

// Analyses the done runs of every sweep directory together and writes the tables into `out`
// (created). Throws std::runtime_error ("analyze_sweeps: ...") when no done run is found.
SweepAnalysisResult analyze_sweeps(const std::vector<std::filesystem::path>& sweep_dirs,
                                   const std::filesystem::path& out,
                                   const SweepAnalysisOptions& options = {});

}  // namespace shields::analysis
