#pragma once
// The dependency graph of a sweep's runs: which runs may start now (upstream finished with an
// accepted status), which will never run (upstream failed or skipped). Pure bookkeeping: no I/O.
#include <cstddef>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "shields/sweep/catalog.hpp"
#include "shields/sweep/plan.hpp"
#include "shields/sweep/report.hpp"

namespace shields::sweep {

class RunGraph {
 public:
  enum class State { Waiting, Ready, InFlight, Done, Failed, Skipped };

  // `states` from the catalog, by id; a missing or pending/running id starts Waiting.
  RunGraph(const std::vector<PlannedRun>& runs, const std::vector<RunState>& states);

  // The lowest-index ready run, now in flight; nothing if none is ready.
  std::optional<std::size_t> take_ready();
  bool has_ready() const { return !ready_.empty(); }

  // An attempt ended. Interrupted runs go back to Waiting (requeue=false) or Ready (requeue=true).
  void complete(std::size_t index, Outcome outcome, const std::string& status, bool requeue);

  // Runs newly skipped since the last call, with the reason (to be written to the catalog).
  std::vector<std::pair<std::size_t, std::string>> take_skipped();

  State state(std::size_t index) const { return nodes_[index].state; }
  std::size_t size() const { return nodes_.size(); }
  std::size_t count(State s) const { return counts_[static_cast<int>(s)]; }
  // No run is ready or in flight, and none waits on a run that could still finish.
  bool finished() const;

 private:
  struct Node {
    State state = State::Waiting;
    std::string status;
    std::optional<std::size_t> upstream;
    std::vector<std::string> when;
    std::vector<std::size_t> downstream;
  };
  void set_state(std::size_t index, State s);
  void evaluate(std::size_t index);
  void skip(std::size_t index, const std::string& reason);

  const std::vector<PlannedRun>* runs_;
  std::vector<Node> nodes_;
  std::set<std::size_t> ready_;
  std::size_t counts_[6] = {0, 0, 0, 0, 0, 0};
  std::vector<std::pair<std::size_t, std::string>> skipped_;
};

}  // namespace shields::sweep
