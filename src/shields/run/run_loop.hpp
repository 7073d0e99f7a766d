#pragma once
// The run loop of `shields run`: steps the bed, lets the protocol act after every step, writes the
// outputs due, checkpoints on request (signals, --stop-at-step, --max-wall-seconds, the checkpoint
// interval), shows progress, and writes the results at the end.
#include <cstdint>
#include <memory>
#include <vector>

#include "shields/engine/simulation.hpp"
#include "shields/io/checkpoint.hpp"
#include "shields/model/params.hpp"
#include "shields/run/progress.hpp"
#include "shields/run/protocol.hpp"
#include "shields/run/rest_window.hpp"
#include "shields/run/run.hpp"
#include "shields/run/run_outputs.hpp"
#include "shields/run/run_summary.hpp"

namespace shields {

// A Simulation seen as a protocol's Bed. Rest is the simulation's test at this step, or with
// model.rest_window > 0 the verdict of the last block of the rest window (run/rest_window.hpp),
// whose block restarts when the protocol sets Θ.
class SimulationBed final : public Bed {
 public:
  explicit SimulationBed(Simulation& sim) : sim_(sim), rest_(sim.model()) {}
  double time() const override { return sim_.time(); }
  std::int64_t step() const override { return sim_.step_count(); }
  double theta() const override { return sim_.theta(); }
  void set_theta(double theta) override {
    sim_.set_theta(theta);
    rest_.restart(sim_);
  }
  double a_max() const override { return sim_.observables().a_max; }
  double mean_vx() const override { return sim_.observables().mean_vx; }
  double local_flux(double window) const override;
  bool at_rest() const override { return rest_.on() ? rest_.at_rest() : sim_.at_rest(); }
  double failure_depth(double a_thresh) override;
  RestWindow& rest_window() { return rest_; }

 private:
  Simulation& sim_;
  RestWindow rest_;
  mutable std::vector<double> flux_sums_;  // local_flux's window sums
};

class RunLoop : private RunContext {
 public:
  // `protocol`: the run's protocol made from `params` (setup_run, run_simulation); null: made here.
  RunLoop(ParamSet params, const RunOptions& options, Simulation sim,
          std::unique_ptr<Protocol> protocol = nullptr);
  // A run of a bed that its caller owns and keeps (run_simulation, run.hpp): `sim` outlives the
  // loop, which leaves it at the step where the run ended or stopped.
  struct Borrowed {};
  RunLoop(ParamSet params, const RunOptions& options, Simulation& sim, Borrowed,
          std::unique_ptr<Protocol> protocol = nullptr);
  // A fresh run: config.toml, empty output files, the protocol's start, and a first checkpoint
  // (so that a run stopped by a full disk at any moment can be resumed).
  void start();
  // A resumed run: outputs and protocol as the checkpoint left them.
  void restore(const io::Checkpoint& c, double wall_seconds, std::int64_t neighbor_list_builds);
  // Runs to the end or to a stop request; returns the exit status (run.hpp).
  int execute();

 private:
  int loop();
  bool run_operations();
  // Updaters, the custom force and the quantities of one's own (run/run_actions.cpp).
  Simulation& sim() override { return sim_; }
  void change_state(const StateChange& change) override;
  bool run_updaters();
  void refresh_custom_force();
  bool acted_on() const { return !opt_.updaters.empty() || opt_.custom_force.has_value(); }
  bool records_operations() const { return acted_on() || !opt_.logged.empty(); }
  // config.toml: the configuration, and a note of what else changed or was logged with the run.
  std::string config_text() const;
  void save_operations(io::Checkpoint& c) const;
  // A resume's check that the same updaters, custom force and logged names are given again, and
  // the force of the checkpoint restored; an Error before anything is written.
  void restore_operations(const io::Checkpoint& c);
  nlohmann::json summary_operations() const;
  void apply_schedule();
  void write_checkpoint(double wall_seconds);
  void finish(std::int64_t steps_this_session, double session_wall);
  std::string main_results() const;

  RunLoop(ParamSet params, const RunOptions& options, std::unique_ptr<Simulation> own,
          Simulation* borrowed, std::unique_ptr<Protocol> protocol);

  ParamSet params_;
  RunOptions opt_;
  std::unique_ptr<Simulation> own_;  // the bed of a run that owns it (null: borrowed)
  Simulation& sim_;
  SimulationBed bed_;
  std::unique_ptr<Protocol> protocol_;
  RunOutputs outputs_;
  Progress progress_;
  double wall_before_ = 0;
  std::int64_t checkpoint_step_ = -1;  // the step of checkpoint.bin on disk (-1: none)
  std::int64_t builds_before_ = 0;  // neighbour-list builds of earlier sessions
  std::int64_t state_changes_ = 0;  // made by updaters, all sessions
  std::int64_t neighbor_list_builds() const;
};

}  // namespace shields
