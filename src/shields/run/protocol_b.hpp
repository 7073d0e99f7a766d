#pragma once
// Protocol B (docs/model.md, docs/protocols.md): onset. From a bed at rest, Θ is raised by a factor
// (1 + ramp_fraction) after every check window in which the bed stays at rest. When a window ends
// with the bed not at rest, Θ is held until the bed is at rest again (an event: "rearrangement",
// or "temporary" if it turned mobile on the way) or until the horizon t_max, counted from the
// event's start, has passed: the same clock as protocol A's "never stopped". Then a bed whose mean
// v̄_g over the second half of the horizon is above mobile_speed is in permanent motion (the run
// ends "failed" at Θ_failure); one that is neither at rest nor mobile ends the run undecided
// ("t_max"). run.t_hold_max > 0 adds an early verdict for quick looks (biased: docs/protocols.md):
// permanent when still mobile t_hold_max after turning mobile, its mean v̄_g over the second half
// of that time above mobile_speed (a bed slower than that holds on, its clock restarting when it
// turns mobile again). The run also ends at theta_max ("theta_max").
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "shields/run/protocol.hpp"

namespace shields {

struct OnsetSettings {
  double a_thresh = 0.1;           // model.a_thresh, g'
  std::int64_t window_steps = 1;   // run.check_window in steps
  std::int64_t sample_every = 1;   // steps between samples of v̄_g during a hold
  double t_max = 0, t_hold_max = 0, ramp_fraction = 0, theta_max = 0;
  // A hold turns mobile when a_max > mobile_accel_ratio a_thresh and mobile_scale v̄_g >
  // mobile_speed (run.mobile_accel_ratio; run.mobile_speed with mobile_scale = 1 for
  // run.mobile_measure = mean_speed, the defaults of docs/protocols.md §7.3; run.mobile_flux with
  // mobile_scale = N D_s / W for grain_flux, docs/protocols.md).
  double mobile_accel_ratio = 10.0, mobile_speed = 0.04, mobile_scale = 1.0;
  // run.mobile_measure = local_flux: the measure is Bed::local_flux(mobile_window) against
  // run.mobile_flux (mobile_scale = 1), in place of v̄_g; 0: v̄_g.
  double mobile_window = 0;
  // t_m ends when v̄_g first reaches this fraction of its late-time mean (run.mobilization_fraction).
  double mobilization_fraction = 0.9;

  static OnsetSettings from(const ParamSet& params, const Model& model);
};

struct OnsetEvent {
  enum Kind : std::int32_t { rearrangement = 0, temporary = 1, permanent = 2, open = -1 };
  double theta = 0, start = 0, end = -1, failure_depth = 0, first_mobile = -1;
  std::int32_t kind = open;
};
const char* event_kind_name(std::int32_t kind);

// Bed::local_flux of n grains at x (in [0, W)) moving at vx: the largest Σ v_x / w_k over
// floor(W / window) windows of width w_k = W / count (at least one window); `sums` is scratch
// for the windows' sums, kept by the caller so that a hold's every step allocates nothing.
double local_flux(const double* x, const double* vx, std::size_t n, double width, double window,
                  std::vector<double>& sums);
inline double local_flux(const double* x, const double* vx, std::size_t n, double width,
                         double window) {
  std::vector<double> sums;
  return local_flux(x, vx, n, width, window, sums);
}

class ProtocolB final : public Protocol {
 public:
  explicit ProtocolB(const OnsetSettings& s) : s_(s) {}
  std::string name() const override { return "B"; }
  void start(Bed& bed) override;
  void update(Bed& bed) override;
  void save(io::CheckpointSection& section) const override;
  void load(const io::CheckpointSection& section) override;
  void results(nlohmann::json& r) const override;
  void write_files(const std::filesystem::path& dir) const override;
  bool bounded_by_t_max() const override { return false; }

  // For tests and the summary.
  bool holding() const { return mode_ == Mode::Hold; }
  const std::vector<OnsetEvent>& events() const { return events_; }
  double theta_failure() const { return theta_failure_; }
  double failure_depth() const { return failure_depth_; }
  double mobilization_time() const { return mobilization_time_; }
  std::string events_csv() const;

 private:
  enum class Mode : std::int32_t { Ramp = 0, Hold = 1 };
  void ramp(Bed& bed);
  void hold(Bed& bed);
  void raise_theta(Bed& bed);
  void sample(double t, double v);
  void fail(Bed& bed, double late_speed);
  double time_to_mobilize(double late_speed) const;

  OnsetSettings s_;
  Mode mode_ = Mode::Ramp;
  std::int64_t window_end_ = 0;
  bool crossed_ = false;  // a_max has crossed a_thresh since the bed was last at rest
  double cross_time_ = 0, cross_depth_ = 0;
  std::vector<OnsetEvent> events_;
  OnsetEvent event_;  // the open hold
  // When the hold last turned mobile after not being mobile at the end of a t_hold_max (the
  // permanent-motion clock; event_.first_mobile keeps the first time); < 0: not mobile since.
  double mobile_since_ = -1;
  // What the hold keeps of its samples of v̄_g: the records (each sample above every earlier one;
  // t_m is the first at or above its target) and the sums of the two late-time means.
  struct HoldSpeed {
    std::vector<double> record_t, record_v;
    double horizon_sum = 0, early_sum = 0;
    std::int64_t horizon_count = 0, early_count = 0;
  };
  HoldSpeed speed_;
  double theta_failure_ = NAN, failure_depth_ = NAN, mobilization_time_ = NAN;
};

}  // namespace shields
