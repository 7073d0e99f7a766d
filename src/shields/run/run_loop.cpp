#include "shields/run/run_loop.hpp"

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>

#include <fmt/format.h>

#include "shields/base/error.hpp"
#include "shields/model/options.hpp"
#include "shields/model/protocol_table.hpp"
#include "shields/run/observers.hpp"
#include "shields/run/protocol_b.hpp"
#include "shields/run/run_checkpoint.hpp"
#include "shields/run/run_setup.hpp"
#include "shields/run/run_summary.hpp"
#include "shields/run/signals.hpp"

namespace shields {

namespace fs = std::filesystem;

namespace {
constexpr std::int64_t max_poll_steps = 128;
}  // namespace

double SimulationBed::local_flux(double window) const {
  const State& s = sim_.state();
  return shields::local_flux(s.x.data(), s.vx.data(), s.size(), s.width, window, flux_sums_);
}

double SimulationBed::failure_depth(double a_thresh) {
  return shields::failure_depth(sim_, a_thresh);
}

RunLoop::RunLoop(ParamSet params, const RunOptions& options, Simulation sim,
                 std::unique_ptr<Protocol> protocol)
    : RunLoop(std::move(params), options, std::make_unique<Simulation>(std::move(sim)), nullptr,
              std::move(protocol)) {}

RunLoop::RunLoop(ParamSet params, const RunOptions& options, Simulation& sim, Borrowed,
                 std::unique_ptr<Protocol> protocol)
    : RunLoop(std::move(params), options, nullptr, &sim, std::move(protocol)) {}

RunLoop::RunLoop(ParamSet params, const RunOptions& options, std::unique_ptr<Simulation> own,
                 Simulation* borrowed, std::unique_ptr<Protocol> protocol)
    : params_(std::move(params)),
      opt_(options),
      own_(std::move(own)),
      sim_(borrowed ? *borrowed : *own_),
      bed_(sim_),
      protocol_(protocol ? std::move(protocol) : make_protocol(params_, sim_.model())),
      outputs_(params_, opt_.out, sim_.model()),
      progress_(!opt_.quiet, opt_.log_interval) {
  if (!opt_.logged.empty()) outputs_.set_logged(&opt_.logged);
}

// The operations due after this step (docs/python.md, Operations); false when one asks to stop.
bool RunLoop::run_operations() {
  bool go_on = true;
  const std::int64_t step = sim_.step_count();
  for (const auto& op : opt_.operations)
    if (step % op.every == 0 || protocol_->ended()) go_on = op.call(sim_) && go_on;
  return go_on;
}

// Θ from the schedule function, where it gives one (a finite value >= 0, else OptionError).
void RunLoop::apply_schedule() {
  const std::optional<double> theta = opt_.theta_schedule(sim_);
  if (!theta) return;
  check_non_negative(*theta, opt_schedule);
  try {
    sim_.model().check_theta(*theta, opt_schedule.text());  // the bounds of model.theta
  } catch (const Error& e) {
    throw OptionError(e.what());
  }
  sim_.set_theta(*theta);
}

void RunLoop::start() {
  write_file_durably(opt_.out / "config.toml", config_text());
  if (opt_.custom_force) refresh_custom_force();  // the force of the first step
  outputs_.start(sim_);
  bed_.rest_window().restart(sim_);
  protocol_->start(bed_);
  write_checkpoint(0.0);
}

void RunLoop::restore(const io::Checkpoint& c, double wall_seconds,
                      std::int64_t neighbor_list_builds) {
  // The restored simulation rebuilt its list from the checkpointed one: not a build of the run.
  builds_before_ = neighbor_list_builds - sim_.neighbor_list().builds();
  restore_operations(c);  // checked before any file is cut back
  outputs_.restore(c, sim_.step_count(), sim_.time());
  protocol_->load(c.section(protocol_section(*protocol_)));
  if (RestWindow& rest = bed_.rest_window(); rest.on())
    rest.load(c.section("rest_window"), sim_.state().size());
  wall_before_ = wall_seconds;
  checkpoint_step_ = sim_.step_count();
}

int RunLoop::execute() {
  try {
    return loop();
  } catch (const NumericalError& e) {
    if (opt_.throw_numerical) throw;
    std::fprintf(stderr, "\nshields: error: %s\n", e.what());
    return exit_numerical;
  } catch (const IoError& e) {
    // Every result file is durable (base/durable_file.hpp) and summary.json is written
    // last: what the run wrote before the failure is complete, and the last checkpoint resumes.
    progress_.clear();
    std::error_code ec;
    if (checkpoint_step_ < 0 || !fs::exists(opt_.out / "checkpoint.bin", ec)) throw;
    throw IoError(fmt::format("{}; the checkpoint at step {} is kept: once the cause is mended, "
                              "continue with: shields run --resume {}",
                              e.what(), checkpoint_step_, opt_.out.string()));
  }
}

int RunLoop::loop() {
  install_stop_signals();  // installed by start_run and resume_run already; a signal is kept
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  auto last_checkpoint = t0, last_progress = t0, last_poll = t0, last_interrupt_poll = t0;
  // The poll below (the clock, --max-wall, checkpoints, progress, the caller's interrupt poll)
  // comes every `poll_every` steps, an interval that adapts to the step rate: doubled (to at most
  // max_poll_steps) while polls come less than 0.05 s apart, halved while they come more than
  // 0.25 s apart, so that it comes at least once per wall second whatever the bed's size. The
  // signal flag (an atomic load) is looked at after every step.
  std::int64_t poll_every = 1, since_poll = 0;
  const double ckpt_interval = params_.real("output.checkpoint_interval");
  const double t_max = protocol_->bounded_by_t_max() ? params_.real("run.t_max") : 0.0;
  const std::int64_t start_step = sim_.step_count();
  if (const int sig = stop_signal(); sig != 0 && !protocol_->ended()) {
    // Signalled during the setup: the first checkpoint (or the resumed one) is on disk.
    write_checkpoint(wall_before_);
    std::fprintf(stderr, "shields: stopped by signal %d before the first step at t = %.6g (step "
                 "%lld); checkpoint written. Continue with: shields run --resume %s\n",
                 sig, sim_.time(), static_cast<long long>(sim_.step_count()), opt_.out.c_str());
    return exit_signalled(sig);
  }
  while (!protocol_->ended()) {
    sim_.step();
    check_numerics(sim_);
    bed_.rest_window().after_step(sim_);
    protocol_->update(bed_);
    if (opt_.theta_schedule && sim_.step_count() % opt_.schedule_every == 0) apply_schedule();
    const bool updater_stop = !opt_.updaters.empty() && !run_updaters();
    if (opt_.custom_force && opt_.custom_force->every > 0 &&
        sim_.step_count() % opt_.custom_force->every == 0)
      refresh_custom_force();
    outputs_.after_step(sim_, protocol_->ended());
    const bool operation_stop =
        (!opt_.operations.empty() && !run_operations()) || updater_stop;
    // Stop requests: a signal after every step, --stop-at-step at its own step, the rest at the
    // adaptive poll.
    if (++since_poll < poll_every && stop_signal() == 0 && !protocol_->ended() &&
        !operation_stop && sim_.step_count() != opt_.stop_at_step.value_or(-1))
      continue;
    since_poll = 0;
    const auto now = clock::now();
    const double since_poll_s = std::chrono::duration<double>(now - last_poll).count();
    last_poll = now;
    if (since_poll_s < 0.05 && poll_every < max_poll_steps) poll_every *= 2;
    else if (since_poll_s > 0.25 && poll_every > 1) poll_every /= 2;
    const double since_start = std::chrono::duration<double>(now - t0).count();
    int sig = stop_signal();
    if (sig == 0 && opt_.poll_interrupt &&
        std::chrono::duration<double>(now - last_interrupt_poll).count() >= 0.1) {
      last_interrupt_poll = now;
      sig = opt_.poll_interrupt();
    }
    const bool stop_requested =
        sig != 0 || operation_stop || (opt_.stop_at_step && sim_.step_count() >= *opt_.stop_at_step) ||
        (opt_.max_wall_seconds && since_start >= *opt_.max_wall_seconds);
    if (stop_requested && !protocol_->ended()) {
      write_checkpoint(wall_before_ + since_start);
      progress_.clear();
      if (opt_.temporary_out)  // removed by its caller: nothing to continue from
        std::fprintf(stderr, "shields: stopped at t = %.6g (step %lld); the run's directory is "
                     "temporary and not kept (give out= to keep a resumable checkpoint)\n",
                     sim_.time(), static_cast<long long>(sim_.step_count()));
      else
        std::fprintf(stderr,
                     "shields: stopped at t = %.6g (step %lld); checkpoint written. Continue "
                     "with: shields run --resume %s\n",
                     sim_.time(), static_cast<long long>(sim_.step_count()), opt_.out.c_str());
      return sig != 0 ? exit_signalled(sig) : exit_interrupted;
    }
    if (ckpt_interval > 0 &&
        std::chrono::duration<double>(now - last_checkpoint).count() >= ckpt_interval) {
      write_checkpoint(wall_before_ + since_start);
      last_checkpoint = now;
    }
    if (std::chrono::duration<double>(now - last_progress).count() >= progress_.interval()) {
      progress_.show(sim_, since_start, sim_.step_count() - start_step, t_max,
                     outputs_.logged_values());
      last_progress = now;
    }
  }
  progress_.clear();
  finish(sim_.step_count() - start_step, std::chrono::duration<double>(clock::now() - t0).count());
  return exit_ok;
}

std::int64_t RunLoop::neighbor_list_builds() const {
  return builds_before_ + sim_.neighbor_list().builds();
}

void RunLoop::write_checkpoint(double wall_seconds) {
  write_run_checkpoint(opt_.out / "checkpoint.bin", params_, sim_, wall_seconds,
                       neighbor_list_builds(), outputs_, *protocol_,
                       [this](io::Checkpoint& c) {
                         save_operations(c);
                         if (const RestWindow& rest = bed_.rest_window(); rest.on())
                           rest.save(c.section("rest_window"));
                       });
  checkpoint_step_ = sim_.step_count();
}

void RunLoop::finish(std::int64_t steps_this_session, double session_wall) {
  outputs_.finish(sim_);
  protocol_->write_files(opt_.out);
  const RunPerformance perf{wall_before_ + session_wall, steps_this_session, session_wall,
                            neighbor_list_builds()};
  // summary.json last: its existence means every other result file is complete.
  write_file_durably(opt_.out / "summary.json",
                     run_summary(params_, sim_, *protocol_, perf, summary_operations()).dump(2) +
                         "\n");
  std::error_code ec;
  fs::remove(opt_.out / "checkpoint.bin", ec);
  checkpoint_step_ = -1;
  sync_directory(opt_.out);
  if (!opt_.quiet)
    std::fprintf(stderr, "shields: %s at t = %.6g after %lld steps%s; results in %s\n",
                 protocol_->status().c_str(), sim_.time(),
                 static_cast<long long>(sim_.step_count()), main_results().c_str(),
                 opt_.out.c_str());
}

// The protocol's own numeric results (its row's result fields: A's t_stop, B's Θ_f, failure
// depth and t_m) for the closing line, ": theta_failure = 0.512, ..." or "".
std::string RunLoop::main_results() const {
  const ProtocolEntry* row = find_protocol(protocol_->name());
  if (!row || !row->results) return "";
  std::vector<ResultField> fields;
  row->results(fields);
  nlohmann::json r;
  protocol_->results(r);
  std::string out;
  for (const ResultField& f : fields) {
    const std::string key = f.path.substr(f.path.rfind('.') + 1);
    if (f.type != "REAL" || !r.contains(key) || !r[key].is_number()) continue;
    out += fmt::format("{}{} = {:.6g}", out.empty() ? ": " : ", ", key, r[key].get<double>());
  }
  return out;
}

}  // namespace shields
