// Fixed Θ (run.protocol = "fixed"): the bed at a constant Shields number until t_max.
#include "shields/run/protocol.hpp"

namespace shields {

namespace {

class FixedProtocol final : public Protocol {
 public:
  explicit FixedProtocol(const ParamSet& params) : t_max_(params.real("run.t_max")) {}
  std::string name() const override { return "fixed"; }
  void update(Bed& bed) override {
    if (past(bed, t_max_)) end("completed");
  }

 private:
  double t_max_;
};

}  // namespace

std::unique_ptr<Protocol> make_fixed_protocol(const ParamSet& params, const Model&) {
  return std::make_unique<FixedProtocol>(params);
}

}  // namespace shields
