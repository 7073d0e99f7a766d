#pragma once
// Rest over a window (model.rest_window = T > 0; docs/protocols.md §6.3, "Rest under a forcing"):
// the test of rest averaged over blocks of T instead of taken at one step, for beds whose grains
// a forcing keeps moving in place (the turbulent fluctuations of docs/model.md). A block starts
// at the run's start, at every change of Θ by the protocol and of the state by an updater, and
// at the end of the block before; at its end the bed is at rest when every grain's mean velocity
// over the block, its displacement / T, is below v_thresh and its mean acceleration, its change
// of velocity / T, below a_thresh: the averages of the instantaneous test's two quantities. A
// grain held in place has a bounded displacement and velocity, so its averages vanish as T grows;
// a grain carried along keeps its mean velocity. Displacements in x are taken to the nearest
// periodic image, exact while no grain's speed during the block exceeded W / (2T) (a block with a
// faster grain is not at rest). The verdict holds until the next block ends; a block that has
// not ended since a change is not at rest.
#include <cmath>
#include <cstdint>
#include <vector>

#include "shields/engine/simulation.hpp"
#include "shields/io/checkpoint.hpp"

namespace shields {

// A block's motion: max_i |Δr_i| / T and max_i |Δv_i| / T from the grains at its start (by id:
// x0[id], ...) to `now`, Δx to the nearest periodic image.
struct BlockMotion {
  double speed = 0, accel = 0;
};
BlockMotion block_motion(const State& now, const std::vector<double>& x0,
                         const std::vector<double>& y0, const std::vector<double>& vx0,
                         const std::vector<double>& vy0, double T);
// The verdict on a block whose fastest grain had speed `fastest`: at rest when no grain could
// have passed half the width (so that the image is the displacement), motion.speed < v_thresh
// and motion.accel < a_thresh.
bool block_at_rest(const BlockMotion& motion, double fastest, double T, double width,
                   double a_thresh, double v_thresh);

class RestWindow {
 public:
  // The window of `model` (off when model.rest_window = 0: at_rest() is then not to be asked).
  explicit RestWindow(const Model& model);
  bool on() const { return steps_ > 0; }
  std::int64_t steps() const { return steps_; }  // T in steps
  // A new block from the bed as it is now (the verdict: not at rest).
  void restart(const Simulation& sim);
  // After every step: the block's fastest grain, and its verdict at its end.
  void after_step(const Simulation& sim);
  bool at_rest() const { return at_rest_; }
  // The largest mean speed |Δr_i| / T of the last block that ended (V_s; NaN before the first).
  double last_mean_speed() const { return last_speed_; }

  void save(io::CheckpointSection& s) const;
  // A checkpoint's block of a bed of n grains (an Error naming the section if it is not one).
  void load(const io::CheckpointSection& s, std::size_t n);

 private:
  void take(const Simulation& sim);
  double T_ = 0, a_thresh_ = 0, v_thresh_ = 0;
  std::int64_t steps_ = 0;
  std::int64_t start_ = 0;   // the block's first step
  double fastest_ = 0;       // the largest speed of any grain during the block
  bool at_rest_ = false;
  double last_speed_ = NAN;
  std::vector<double> x_, y_, vx_, vy_;  // the grains at the block's start, by id
};

}  // namespace shields
