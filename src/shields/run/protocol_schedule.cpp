// A Θ(t) schedule (run.protocol = "schedule", docs/protocols.md): Θ set from run.theta_schedule,
// pairs (t_k, Θ_k) with increasing times, each Θ_k from the first step whose time reaches t_k (at
// t_k = 0: from the start), until t_max ("completed"); empty, Θ stays model.theta. Between the times Θ stays constant; a
// protocol B ramp given its own steps' times and values is reproduced bit for bit.
#include <cmath>
#include <vector>

#include <fmt/format.h>

#include "shields/base/error.hpp"
#include "shields/run/protocol.hpp"

namespace shields {

namespace {

class ScheduleProtocol final : public Protocol {
 public:
  ScheduleProtocol(const ParamSet& params, const Model& model) : t_max_(params.real("run.t_max")) {
    const auto& pairs = params.real_list("run.theta_schedule");
    if (pairs.size() % 2 != 0)
      throw Error(fmt::format("run.theta_schedule: give pairs t, theta (an even count of numbers), "
                              "got {} numbers",
                              pairs.size()));
    for (std::size_t k = 0; k < pairs.size(); k += 2) {
      if (k > 0 && !(pairs[k] > pairs[k - 2]))
        throw Error(fmt::format("run.theta_schedule: the times must increase: t = {} after t = {}",
                                pairs[k], pairs[k - 2]));
      // Each Θ under the bounds of model.theta, up front (model/model.hpp, check_theta).
      model.check_theta(pairs[k + 1], fmt::format("run.theta_schedule (t = {})", pairs[k]));
      times_.push_back(pairs[k]);
      thetas_.push_back(pairs[k + 1]);
    }
  }
  std::string name() const override { return "schedule"; }
  void start(Bed& bed) override { apply(bed); }
  void update(Bed& bed) override {
    apply(bed);
    if (past(bed, t_max_)) end("completed");
  }
  void save(io::CheckpointSection& s) const override {
    s.put("next", static_cast<std::int64_t>(next_));
  }
  void load(const io::CheckpointSection& s) override {
    const auto next = s.get<std::int64_t>("next");
    if (next < 0 || static_cast<std::size_t>(next) > times_.size())
      throw Error(fmt::format("checkpoint: schedule position {} is not one of run.theta_schedule's "
                              "{} entries",
                              next, times_.size()));
    next_ = static_cast<std::size_t>(next);
  }

 private:
  void apply(Bed& bed) {
    while (next_ < times_.size() && bed.time() >= times_[next_]) bed.set_theta(thetas_[next_++]);
  }

  double t_max_;
  std::vector<double> times_, thetas_;
  std::size_t next_ = 0;
};

}  // namespace

std::unique_ptr<Protocol> make_schedule_protocol(const ParamSet& params, const Model& model) {
  return std::make_unique<ScheduleProtocol>(params, model);
}

}  // namespace shields
