#pragma once
// Protocols (docs/protocols.md §6, §7): what a run does to the bed after each step, and when it ends.
//
// A protocol sees the bed only through `Bed` (the run loop adapts a Simulation to it; tests drive a
// protocol with a scripted bed), keeps its own state, saves that state in its own checkpoint section
// ("protocol.<name>"), and fills its own result fields of summary.json. The run loop calls
// `start` once on a fresh run, `update` after every step until `ended()`, and `results` /
// `write_files` at the end. A protocol is one file (protocol_<name>.cpp) and one row of
// protocol_registry (model/protocol_table.hpp; factories in registry.hpp), from which run.protocol
// takes its choices.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "shields/io/checkpoint.hpp"
#include "shields/model/model.hpp"
#include "shields/model/params.hpp"
#include "shields/run/registry.hpp"

namespace shields {

// What a protocol observes of the bed after a step, and the one thing it may change (Θ).
class Bed {
 public:
  virtual ~Bed() = default;
  virtual double time() const = 0;
  virtual std::int64_t step() const = 0;
  virtual double theta() const = 0;
  virtual void set_theta(double theta) = 0;
  virtual double a_max() const = 0;    // max_i |a_i|, g'
  virtual double mean_vx() const = 0;  // v̄_g, V_s
  // The largest grain flux per unit width over floor(W / window) equal windows of the bed's
  // width (one window where W < 2 window): max_k Σ_{x_i in window k} v_x,i D_s / w_k, V_s
  // (run.mobile_measure = local_flux, docs/protocols.md).
  virtual double local_flux(double window) const = 0;
  virtual bool at_rest() const = 0;    // a_max < a_thresh and every speed < v_thresh (docs/protocols.md §6.3)
  // Mean depth y_surf - y_i of the grains with |a_i| > a_thresh now; NaN when there are none.
  virtual double failure_depth(double a_thresh) = 0;
};

class Protocol {
 public:
  virtual ~Protocol() = default;
  virtual std::string name() const = 0;
  // Once, before the first step of a fresh run (not on resume).
  virtual void start(Bed& /*bed*/) {}
  // After every step.
  virtual void update(Bed& bed) = 0;
  // Its state, in the checkpoint section "protocol.<name>" (nothing for a stateless protocol).
  virtual void save(io::CheckpointSection& /*section*/) const {}
  virtual void load(const io::CheckpointSection& /*section*/) {}
  // Its result fields of summary.json's "results" (the summary writer sets every other one null).
  virtual void results(nlohmann::json& /*results*/) const {}
  // Files it writes into the run directory at the end, besides those of every run.
  virtual void write_files(const std::filesystem::path& /*dir*/) const {}
  // Whether the run ends by t_max at the latest, so that progress can show the time left.
  virtual bool bounded_by_t_max() const { return true; }

  bool ended() const { return ended_; }
  const std::string& status() const { return status_; }  // summary.json "status"

 protected:
  // Ends the run with one of the statuses of the protocol's registry row (else std::logic_error).
  void end(std::string status);
  // Whether `bed` has reached t_max (the shared end condition of every protocol).
  static bool past(const Bed& bed, double t_max) { return bed.time() >= t_max - 1e-12; }

 private:
  bool ended_ = false;
  std::string status_ = "running";
};

// The protocol that run.protocol names (a row of protocol_registry, model/protocol_table.hpp).
std::unique_ptr<Protocol> make_protocol(const ParamSet& params, const Model& model);

}  // namespace shields
