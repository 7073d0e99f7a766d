// Protocol A (docs/protocols.md §6): cessation. A mobile bed at fixed Θ until it comes to rest ("stopped",
// result t_stop) or t_max passes ("mobile").
#include <cmath>

#include "shields/run/protocol.hpp"

namespace shields {

namespace {

class ProtocolA final : public Protocol {
 public:
  explicit ProtocolA(const ParamSet& params) : t_max_(params.real("run.t_max")) {}
  std::string name() const override { return "A"; }
  void update(Bed& bed) override {
    if (bed.at_rest()) {
      t_stop_ = bed.time();
      end("stopped");
    } else if (past(bed, t_max_)) {
      end("mobile");
    }
  }
  void results(nlohmann::json& r) const override {
    if (std::isfinite(t_stop_)) r["t_stop"] = t_stop_;
  }

 private:
  double t_max_;
  double t_stop_ = NAN;
};

}  // namespace

std::unique_ptr<Protocol> make_protocol_a(const ParamSet& params, const Model&) {
  return std::make_unique<ProtocolA>(params);
}

}  // namespace shields
