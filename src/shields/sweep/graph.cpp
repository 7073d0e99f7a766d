#include "shields/sweep/graph.hpp"

#include <algorithm>
#include <map>

#include <fmt/format.h>

namespace shields::sweep {

RunGraph::RunGraph(const std::vector<PlannedRun>& runs, const std::vector<RunState>& states)
    : runs_(&runs), nodes_(runs.size()) {
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < runs.size(); ++i) index[runs[i].id] = i;
  for (const auto& s : states) {
    auto it = index.find(s.id);
    if (it == index.end()) continue;
    Node& n = nodes_[it->second];
    if (s.state == kDone) n.state = State::Done, n.status = s.status;
    else if (s.state == kFailed) n.state = State::Failed;
    else if (s.state == kSkipped) n.state = State::Skipped;
  }
  for (const auto& n : nodes_) ++counts_[static_cast<int>(n.state)];
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (runs[i].upstream.empty()) continue;
    auto it = index.find(runs[i].upstream);
    if (it == index.end()) continue;  // cannot happen for an expanded plan
    nodes_[i].upstream = it->second;
    nodes_[i].when = runs[i].when;
    nodes_[it->second].downstream.push_back(i);
  }
  for (std::size_t i = 0; i < runs.size(); ++i)
    if (nodes_[i].state == State::Waiting) evaluate(i);
}

void RunGraph::set_state(std::size_t i, State s) {
  --counts_[static_cast<int>(nodes_[i].state)];
  nodes_[i].state = s;
  ++counts_[static_cast<int>(s)];
}

void RunGraph::evaluate(std::size_t i) {
  Node& n = nodes_[i];
  if (n.state != State::Waiting) return;
  if (!n.upstream) {
    set_state(i, State::Ready);
    ready_.insert(i);
    return;
  }
  const Node& up = nodes_[*n.upstream];
  const std::string& up_id = (*runs_)[*n.upstream].id;
  switch (up.state) {
    case State::Done:
      if (n.when.empty() || std::find(n.when.begin(), n.when.end(), up.status) != n.when.end()) {
        set_state(i, State::Ready);
        ready_.insert(i);
      } else {
        std::string want;
        for (const auto& w : n.when) want += (want.empty() ? "" : "|") + w;
        skip(i, fmt::format("upstream run {} ended with status '{}', not {}", up_id, up.status,
                            want));
      }
      break;
    case State::Failed:
      skip(i, fmt::format("upstream run {} failed", up_id));
      break;
    case State::Skipped:
      skip(i, fmt::format("upstream run {} was skipped", up_id));
      break;
    default:
      break;  // still to come
  }
}

void RunGraph::skip(std::size_t i, const std::string& reason) {
  set_state(i, State::Skipped);
  skipped_.emplace_back(i, reason);
  for (std::size_t d : nodes_[i].downstream) evaluate(d);
}

std::optional<std::size_t> RunGraph::take_ready() {
  if (ready_.empty()) return std::nullopt;
  std::size_t i = *ready_.begin();
  ready_.erase(ready_.begin());
  set_state(i, State::InFlight);
  return i;
}

void RunGraph::complete(std::size_t i, Outcome outcome, const std::string& status, bool requeue) {
  Node& n = nodes_[i];
  switch (outcome) {
    case Outcome::Done:
      set_state(i, State::Done);
      n.status = status;
      break;
    case Outcome::Failed:
      set_state(i, State::Failed);
      break;
    case Outcome::Interrupted:
      set_state(i, requeue ? State::Ready : State::Waiting);
      if (requeue) ready_.insert(i);
      return;
  }
  for (std::size_t d : n.downstream) evaluate(d);
}

std::vector<std::pair<std::size_t, std::string>> RunGraph::take_skipped() {
  std::vector<std::pair<std::size_t, std::string>> out;
  out.swap(skipped_);
  return out;
}

bool RunGraph::finished() const {
  return count(State::Done) + count(State::Failed) + count(State::Skipped) == nodes_.size();
}

}  // namespace shields::sweep
