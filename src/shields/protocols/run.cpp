#include "shields/protocols/run.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "shields/engine/placement.hpp"
#include "shields/engine/simulation.hpp"
#include "shields/io/checkpoint.hpp"
#include "shields/io/state_file.hpp"
#include "shields/io/trajectory_output.hpp"
#include "shields/model/error.hpp"
#include "shields/protocols/observers.hpp"
#include "shields/version.hpp"

namespace shields {

namespace fs = std::filesystem;

namespace {

std::atomic<int> g_signal{0};
extern "C" void on_signal(int s) { g_signal.store(s); }

class NumericalError : public Error {
 public:
  using Error::Error;
};

// Files a run owns in its directory (removed by --force, never anything else).
const char* const owned_files[] = {"config.toml",  "timeseries.csv", "profiles.csv",
                                   "events.csv",   "final_state.csv", "summary.json",
                                   "checkpoint.bin", "checkpoint.bin.tmp", "trajectory.h5",
                                   "trajectory.dump", "trajectory.pvd"};

enum class BMode : std::int32_t { Ramp = 0, Hold = 1 };
enum EventKind : std::int32_t { rearrangement = 0, temporary = 1, permanent = 2, open_event = -1 };

const char* event_kind_name(std::int32_t k) {
  switch (k) {
    case rearrangement: return "rearrangement";
    case temporary: return "temporary";
    case permanent: return "permanent";
  }
  return "open";
}

std::int64_t steps_for(double interval, double dt) {
  return interval > 0 ? std::max<std::int64_t>(1, std::llround(interval / dt)) : 0;
}

void truncate_or_create(const fs::path& p, std::uint64_t bytes) {
  std::error_code ec;
  if (!fs::exists(p, ec)) std::ofstream(p).close();
  fs::resize_file(p, bytes, ec);
  if (ec) throw Error(fmt::format("cannot restore '{}' to its checkpointed size: {}", p.string(),
                                  ec.message()));
}

class Appender {
 public:
  void open(const fs::path& p) {
    f_ = std::fopen(p.string().c_str(), "ab");
    if (!f_) throw Error(fmt::format("cannot open '{}' for writing", p.string()));
  }
  ~Appender() {
    if (f_) std::fclose(f_);
  }
  void write(const std::string& s) {
    if (std::fwrite(s.data(), 1, s.size(), f_) != s.size()) throw Error("write failed (disk full?)");
  }
  std::uint64_t flush_and_size() {
    std::fflush(f_);
    return static_cast<std::uint64_t>(std::ftell(f_));
  }

 private:
  std::FILE* f_ = nullptr;
};

class RunDriver {
 public:
  RunDriver(ParamSet params, const RunOptions& opt, Simulation sim)
      : params_(std::move(params)), opt_(opt), sim_(std::move(sim)) {
    const std::string& p = params_.string("run.protocol");
    protocol_ = p == "A" ? Protocol::A : p == "B" ? Protocol::B : Protocol::Fixed;
    const double dt = sim_.model().dt;
    ts_every_ = steps_for(params_.real("output.timeseries_interval"), dt);
    profile_every_ = steps_for(params_.real("output.profile_interval"), dt);
    profile_times_ = params_.real_list("output.profile_times");
    std::sort(profile_times_.begin(), profile_times_.end());
    window_steps_ = std::max<std::int64_t>(
        1, std::llround(params_.real("run.check_window") * sim_.model().collision_time / dt));
    sample_every_ = std::max<std::int64_t>(1, std::llround(0.01 / dt));
    t_max_ = params_.real("run.t_max");
    trajectory_every_ = steps_for(params_.real("output.trajectory_interval"), dt);
    bin_ = params_.real("output.profile_bin");
    progress_ = !opt_.quiet && isatty(STDERR_FILENO);
  }

  void fresh_start() {
    write_file(opt_.out / "config.toml", params_.to_toml());
    for (const char* f : {"timeseries.csv", "profiles.csv"}) truncate_or_create(opt_.out / f, 0);
    ts_.open(opt_.out / "timeseries.csv");
    profiles_.open(opt_.out / "profiles.csv");
    ts_.write("t,theta,mean_vx,a_max,max_speed,kinetic_energy,contacts,surface_height\n");
    if (trajectory_every_)
      trajectory_.open(opt_.out, params_.string("output.trajectory_format"), sim_.state().size(),
                       sim_.state().width, params_.boolean("output.trajectory_forces"));
    b_window_end_ = sim_.step_count() + window_steps_;
    outputs_after_step();
  }

  void restore(const io::Checkpoint& c) {
    truncate_or_create(opt_.out / "timeseries.csv", c.timeseries_bytes);
    truncate_or_create(opt_.out / "profiles.csv", c.profiles_bytes);
    ts_.open(opt_.out / "timeseries.csv");
    profiles_.open(opt_.out / "profiles.csv");
    if (trajectory_every_)
      trajectory_.open_append(opt_.out, params_.string("output.trajectory_format"), c.step,
                              params_.boolean("output.trajectory_forces"));
    profile_snapshots_ = c.profile_snapshots;
    next_profile_time_ = c.next_profile_time;
    wall_before_ = c.wall_seconds;
    b_mode_ = static_cast<BMode>(c.b_mode);
    b_window_end_ = c.b_window_end;
    crossed_ = c.b_crossed != 0;
    cross_time_ = c.b_cross_time;
    cross_depth_ = c.b_cross_depth;
    events_ = c.events;
    event_ = c.open_event;
    sample_t_ = c.sample_t;
    sample_v_ = c.sample_v;
  }

  int execute() {
    install_signal_handlers();
    const auto t0 = std::chrono::steady_clock::now();
    auto last_checkpoint = t0, last_progress = t0;
    const double ckpt_interval = params_.real("output.checkpoint_interval");
    const std::int64_t start_step = sim_.step_count();
    while (!ended_) {
      sim_.step();
      check_numerics();
      protocol_update();
      outputs_after_step();
      if ((sim_.step_count() & 127) != 0 && !ended_) continue;
      const auto now = std::chrono::steady_clock::now();
      const double since_start = std::chrono::duration<double>(now - t0).count();
      const int sig = g_signal.load();
      const bool stop_requested =
          sig != 0 || (opt_.stop_at_step >= 0 && sim_.step_count() >= opt_.stop_at_step) ||
          (opt_.max_wall_seconds > 0 && since_start >= opt_.max_wall_seconds);
      if (stop_requested && !ended_) {
        wall_ = wall_before_ + since_start;
        write_checkpoint();
        clear_progress();
        std::fprintf(stderr,
                     "shields: stopped at t = %.6g (step %lld); checkpoint written. Continue with: "
                     "shields run --resume %s\n",
                     sim_.time(), static_cast<long long>(sim_.step_count()), opt_.out.c_str());
        return sig == SIGINT ? 130 : sig == SIGTERM ? 143 : exit_interrupted;
      }
      if (ckpt_interval > 0 &&
          std::chrono::duration<double>(now - last_checkpoint).count() >= ckpt_interval) {
        wall_ = wall_before_ + since_start;
        write_checkpoint();
        last_checkpoint = now;
      }
      if (progress_ && std::chrono::duration<double>(now - last_progress).count() > 0.5) {
        show_progress(since_start, sim_.step_count() - start_step);
        last_progress = now;
      }
    }
    clear_progress();
    const double run_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    wall_ = wall_before_ + run_wall;
    finish(sim_.step_count() - start_step, run_wall);
    return exit_ok;
  }

 private:
  static void write_file(const fs::path& p, const std::string& text) {
    std::ofstream f(p, std::ios::binary);
    f << text;
    if (!f) throw Error(fmt::format("cannot write '{}'", p.string()));
  }

  static void install_signal_handlers() {
    g_signal.store(0);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
  }

  void check_numerics() {
    const auto& o = sim_.observables();
    if (!std::isfinite(o.a_max) || !std::isfinite(o.kinetic_energy) || o.max_speed > 1e6)
      throw NumericalError(fmt::format(
          "numerical blow-up at t = {:.6g} (step {}): a_max = {}, max speed = {}; reduce "
          "run.dt_fraction or check the stiffness",
          sim_.time(), sim_.step_count(), o.a_max, o.max_speed));
  }

  // --- protocols -----------------------------------------------------------------------------
  void protocol_update() {
    const double t = sim_.time();
    switch (protocol_) {
      case Protocol::Fixed:
        if (t >= t_max_ - 1e-12) end("completed");
        break;
      case Protocol::A:
        if (sim_.at_rest()) {
          t_stop_ = t;
          end("stopped");
        } else if (t >= t_max_ - 1e-12) {
          end("mobile");
        }
        break;
      case Protocol::B:
        protocol_b_update();
        if (!ended_ && t >= t_max_ - 1e-12) end("t_max");
        break;
    }
  }

  void protocol_b_update() {
    const Model& m = sim_.model();
    const auto& o = sim_.observables();
    const double t = sim_.time();
    // First crossing of a_thresh since the bed was last at rest (MODEL.md §7.4).
    if (!crossed_ && o.a_max > m.a_thresh) {
      crossed_ = true;
      cross_time_ = t;
      cross_depth_ = failure_depth(sim_, m.a_thresh, 1.0);
    }
    if (b_mode_ == BMode::Ramp) {
      if (sim_.step_count() < b_window_end_) return;
      if (sim_.at_rest()) {
        raise_theta();
      } else {
        b_mode_ = BMode::Hold;
        event_ = io::ProtocolEvent{};
        event_.theta = m.theta;
        event_.start = crossed_ ? cross_time_ : t;
        event_.failure_depth = crossed_ ? cross_depth_ : std::nan("");
        event_.kind = open_event;
        sample_t_.clear();
        sample_v_.clear();
      }
      return;
    }
    // Hold: Θ fixed until the bed is at rest again or the motion is permanent.
    if ((sim_.step_count() % sample_every_) == 0) {
      sample_t_.push_back(t);
      sample_v_.push_back(o.mean_vx);
    }
    if (event_.first_mobile < 0 && o.a_max / m.a_thresh > 10.0 && o.mean_vx > 0.04)
      event_.first_mobile = t;
    if (sim_.at_rest()) {
      event_.end = t;
      event_.kind = event_.first_mobile >= 0 ? temporary : rearrangement;
      events_.push_back(event_);
      raise_theta();
      b_mode_ = BMode::Ramp;
    } else if (event_.first_mobile >= 0 &&
               t - event_.first_mobile >= params_.real("run.t_hold_max") - 1e-12) {
      event_.end = t;
      event_.kind = permanent;
      events_.push_back(event_);
      theta_failure_ = m.theta;
      failure_depth_ = event_.failure_depth;
      mobilization_time_ = mobilization_time();
      end("failed");
    }
  }

  void raise_theta() {
    const double next = sim_.model().theta * (1.0 + params_.real("run.ramp_fraction"));
    crossed_ = false;
    b_window_end_ = sim_.step_count() + window_steps_;
    if (next >= params_.real("run.theta_max")) {
      end("theta_max");
      return;
    }
    sim_.set_theta(next);
  }

  // From the first crossing to the first time v̄_g reaches 90 % of its late-time mean (the mean
  // over the second half of the permanent hold).
  double mobilization_time() const {
    const double late_from = event_.first_mobile + 0.5 * params_.real("run.t_hold_max");
    double sum = 0;
    int count = 0;
    for (std::size_t k = 0; k < sample_t_.size(); ++k)
      if (sample_t_[k] >= late_from) sum += sample_v_[k], ++count;
    if (!count) return std::nan("");
    const double target = 0.9 * sum / count;
    for (std::size_t k = 0; k < sample_t_.size(); ++k)
      if (sample_v_[k] >= target) return sample_t_[k] - event_.start;
    return std::nan("");
  }

  void end(const char* status) {
    ended_ = true;
    status_ = status;
  }

  // --- outputs -------------------------------------------------------------------------------
  void outputs_after_step() {
    const std::int64_t step = sim_.step_count();
    if ((ts_every_ && step % ts_every_ == 0) || ended_) write_timeseries_row();
    bool profile = profile_every_ && step % profile_every_ == 0;
    while (next_profile_time_ < profile_times_.size() &&
           sim_.time() >= profile_times_[next_profile_time_] - 1e-12) {
      profile = true;
      ++next_profile_time_;
    }
    if (profile || ended_) write_profile();
    if (trajectory_every_ && (step % trajectory_every_ == 0 || ended_) &&
        last_frame_step_ != step) {
      last_frame_step_ = step;
      trajectory_.append(sim_);
    }
  }

  void write_timeseries_row() {
    if (last_ts_step_ == sim_.step_count()) return;
    last_ts_step_ = sim_.step_count();
    const auto& o = sim_.observables();
    const double ys = surface_height(sim_.state().y, sim_.phi(), 1.0);
    ts_.write(fmt::format("{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{},{:.17g}\n",
                          sim_.time(), sim_.model().theta, o.mean_vx, o.a_max, o.max_speed,
                          o.kinetic_energy, o.contacts, ys));
  }

  void write_profile() {
    if (last_profile_step_ == sim_.step_count()) return;
    last_profile_step_ = sim_.step_count();
    const Profile p = measure_profile(sim_, bin_);
    profiles_.write(profile_csv_rows(p, profile_snapshots_, profile_snapshots_ == 0));
    ++profile_snapshots_;
  }

  void write_checkpoint() {
    io::Checkpoint c;
    c.config_toml = params_.to_toml();
    c.step = sim_.step_count();
    c.dt = sim_.model().dt;
    c.theta = sim_.model().theta;
    c.state = sim_.state();
    c.list_x = sim_.neighbor_list().x_ref();
    c.list_y = sim_.neighbor_list().y_ref();
    c.timeseries_bytes = ts_.flush_and_size();
    c.profiles_bytes = profiles_.flush_and_size();
    c.profile_snapshots = profile_snapshots_;
    c.next_profile_time = next_profile_time_;
    c.wall_seconds = wall_;
    c.b_mode = static_cast<std::int32_t>(b_mode_);
    c.b_window_end = b_window_end_;
    c.b_crossed = crossed_;
    c.b_cross_time = cross_time_;
    c.b_cross_depth = cross_depth_;
    c.events = events_;
    c.open_event = event_;
    c.sample_t = sample_t_;
    c.sample_v = sample_v_;
    io::write_checkpoint(opt_.out / "checkpoint.bin", c);
  }

  static nlohmann::json number_or_null(double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
  }

  void finish(std::int64_t steps_this_session, double run_wall) {
    ts_.flush_and_size();
    profiles_.flush_and_size();
    const Model& m = sim_.model();
    io::write_state_csv(opt_.out / "final_state.csv", sim_.state(), m, sim_.time());
    if (protocol_ == Protocol::B) write_events_csv();
    const auto& o = sim_.observables();
    nlohmann::json j;
    j["shields_version"] = version;
    j["protocol"] = params_.string("run.protocol");
    j["status"] = status_;
    j["steps"] = sim_.step_count();
    j["simulated_time"] = sim_.time();
    j["dt"] = m.dt;
    j["n"] = m.n;
    j["width"] = m.width;
    j["theta"] = m.theta;
    j["gamma"] = m.gamma;
    j["b"] = m.b;
    j["reynolds"] = m.reynolds();
    nlohmann::json r;
    r["t_stop"] = number_or_null(t_stop_);
    r["theta_failure"] = number_or_null(theta_failure_);
    r["failure_depth"] = number_or_null(failure_depth_);
    r["mobilization_time"] = number_or_null(mobilization_time_);
    r["final"] = {{"mean_vx", o.mean_vx},
                  {"a_max", o.a_max},
                  {"max_speed", o.max_speed},
                  {"kinetic_energy", o.kinetic_energy},
                  {"contacts", o.contacts},
                  {"surface_height", surface_height(sim_.state().y, sim_.phi(), 1.0)}};
    nlohmann::json ev = nlohmann::json::array();
    for (const auto& e : events_)
      ev.push_back({{"theta", e.theta},
                    {"start", e.start},
                    {"end", e.end},
                    {"kind", event_kind_name(e.kind)},
                    {"first_mobile", number_or_null(e.first_mobile >= 0 ? e.first_mobile : NAN)},
                    {"failure_depth", number_or_null(e.failure_depth)}});
    r["events"] = ev;
    j["results"] = r;
    const double rate = run_wall > 0 ? static_cast<double>(steps_this_session) *
                                           static_cast<double>(m.n) / run_wall
                                     : 0.0;
    j["performance"] = {{"wall_seconds", wall_},
                        {"particle_steps_per_second", rate},
                        {"neighbor_list_builds", sim_.neighbor_list().builds()}};
    write_file(opt_.out / "summary.json", j.dump(2) + "\n");
    std::error_code ec;
    fs::remove(opt_.out / "checkpoint.bin", ec);
    if (!opt_.quiet)
      std::fprintf(stderr, "shields: %s at t = %.6g after %lld steps; results in %s\n",
                   status_.c_str(), sim_.time(), static_cast<long long>(sim_.step_count()),
                   opt_.out.c_str());
  }

  void write_events_csv() {
    std::string out = "index,theta,start,end,kind,first_mobile,failure_depth\n";
    for (std::size_t k = 0; k < events_.size(); ++k) {
      const auto& e = events_[k];
      out += fmt::format("{},{:.17g},{:.17g},{:.17g},{},{},{}\n", k, e.theta, e.start, e.end,
                         event_kind_name(e.kind),
                         e.first_mobile >= 0 ? fmt::format("{:.17g}", e.first_mobile) : "",
                         std::isfinite(e.failure_depth) ? fmt::format("{:.17g}", e.failure_depth)
                                                        : "");
    }
    write_file(opt_.out / "events.csv", out);
  }

  void show_progress(double elapsed, std::int64_t steps) {
    const auto& o = sim_.observables();
    std::string eta;
    if (protocol_ != Protocol::B && steps > 0) {
      const double per_step = elapsed / static_cast<double>(steps);
      const double left = (t_max_ - sim_.time()) / sim_.model().dt * per_step;
      eta = fmt::format(" | at most {:.0f} s left", left);
    }
    std::fprintf(stderr, "\r t = %-10.4g Θ = %-8.4g v̄ = %-9.3g a_max = %-9.3g%s   ", sim_.time(),
                 sim_.model().theta, o.mean_vx, o.a_max, eta.c_str());
    std::fflush(stderr);
  }
  void clear_progress() {
    if (progress_) std::fprintf(stderr, "\r%80s\r", "");
  }

  ParamSet params_;
  RunOptions opt_;
  Simulation sim_;
  Protocol protocol_ = Protocol::Fixed;
  std::int64_t trajectory_every_ = 0, last_frame_step_ = -1;
  io::TrajectoryOutput trajectory_;
  std::int64_t ts_every_ = 0, profile_every_ = 0, window_steps_ = 1, sample_every_ = 1;
  std::vector<double> profile_times_;
  std::size_t next_profile_time_ = 0;
  std::int64_t profile_snapshots_ = 0, last_ts_step_ = -1, last_profile_step_ = -1;
  double t_max_ = 0, bin_ = 1, wall_before_ = 0, wall_ = 0;
  bool progress_ = false, ended_ = false;
  std::string status_ = "running";
  Appender ts_, profiles_;
  double t_stop_ = NAN, theta_failure_ = NAN, failure_depth_ = NAN, mobilization_time_ = NAN;
  // Protocol B.
  BMode b_mode_ = BMode::Ramp;
  std::int64_t b_window_end_ = 0;
  bool crossed_ = false;
  double cross_time_ = 0, cross_depth_ = 0;
  std::vector<io::ProtocolEvent> events_;
  io::ProtocolEvent event_;
  std::vector<double> sample_t_, sample_v_;
};

void prepare_directory(const fs::path& out, bool force) {
  std::error_code ec;
  if (fs::exists(out, ec)) {
    if (!fs::is_directory(out, ec))
      throw Error(fmt::format("--out '{}' exists and is not a directory", out.string()));
    if (!fs::is_empty(out, ec)) {
      if (!force)
        throw Error(fmt::format("output directory '{}' is not empty: refusing to overwrite (use "
                                "--force to replace its results, or --resume to continue)",
                                out.string()));
      for (const char* f : owned_files) fs::remove(out / f, ec);
      for (const char* d : {"trajectory", "frames"}) fs::remove_all(out / d, ec);
    }
  }
  fs::create_directories(out, ec);
  if (ec) throw Error(fmt::format("cannot create '{}': {}", out.string(), ec.message()));
}

int run_guarded(RunDriver& driver) {
  try {
    return driver.execute();
  } catch (const NumericalError& e) {
    std::fprintf(stderr, "\nshields: error: %s\n", e.what());
    return exit_numerical;
  }
}

}  // namespace

int start_run(ParamSet params, const RunOptions& options) {
  // Everything is validated and loaded before the directory is touched.
  Model model = Model::from_params(params);
  State initial;
  const std::string& start_from = params.string("run.start_from");
  const bool protocol_b = params.string("run.protocol") == "B";
  if (protocol_b && start_from.empty())
    throw Error("run.protocol = \"B\" needs run.start_from (a protocol-A run directory or a state file)");
  if (!start_from.empty()) {
    io::LoadedState loaded = io::load_start_state(start_from, model.size_ratio);
    if (loaded.state.width <= 0) loaded.state.width = model.width;
    std::int64_t n_large = 0;
    for (auto s : loaded.state.species) n_large += s;
    params.set("system.n", static_cast<std::int64_t>(loaded.state.size()), "run.start_from");
    params.set("system.width", loaded.state.width, "run.start_from");
    params.set("system.large_fraction",
               static_cast<double>(n_large) / static_cast<double>(loaded.state.size()),
               "run.start_from");
    if (protocol_b) {
      double theta0 = params.real("run.theta_start");
      if (theta0 <= 0) theta0 = loaded.theta.value_or(0.0);
      if (theta0 <= 0)
        throw Error("protocol B needs a start Θ > 0: the start state was made at Θ = 0; set "
                    "run.theta_start");
      params.set("model.theta", theta0, "run.theta_start");
    }
    model = Model::from_params(params);
    // Positions into [0, W).
    for (auto& x : loaded.state.x) x -= loaded.state.width * std::floor(x / loaded.state.width);
    initial = std::move(loaded.state);
  } else {
    initial = random_placement(model);
  }
  Simulation sim(model, std::move(initial));
  sim.set_threads(static_cast<int>(params.integer("run.threads")));
  prepare_directory(options.out, options.force);
  RunDriver driver(std::move(params), options, std::move(sim));
  driver.fresh_start();
  return run_guarded(driver);
}

int resume_run(const RunOptions& options) {
  const fs::path ckpt = options.out / "checkpoint.bin";
  std::error_code ec;
  if (fs::exists(options.out / "summary.json", ec))
    throw Error(fmt::format("'{}' holds a finished run (summary.json exists): nothing to resume",
                            options.out.string()));
  if (!fs::exists(ckpt, ec))
    throw Error(fmt::format("cannot resume '{}': no checkpoint.bin there", options.out.string()));
  io::Checkpoint c = io::read_checkpoint(ckpt);
  ParamSet params = ParamSet::from_toml_string(c.config_toml, ckpt.string() + " (configuration)");
  Model model = Model::from_params(params);
  model.set_theta(c.theta);
  if (c.state.size() != static_cast<std::size_t>(model.n) || c.dt != model.dt)
    throw Error(fmt::format("checkpoint '{}' does not match its own configuration", ckpt.string()));
  Simulation sim(model, c.state, c.list_x, c.list_y, c.step);
  sim.set_threads(static_cast<int>(params.integer("run.threads")));
  RunDriver driver(std::move(params), options, std::move(sim));
  driver.restore(c);
  return run_guarded(driver);
}

}  // namespace shields
