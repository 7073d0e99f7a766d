// The tables of a plan's runs: `shields plan` as text (format_plan_table) and as JSON lines.
#include <algorithm>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "shields/sweep/plan.hpp"

namespace shields::sweep {

std::string format_plan_table(const Plan& plan, const std::vector<PlannedRun>& runs) {
  std::size_t points = runs.empty() ? 0 : runs.back().point + 1;
  std::string out = fmt::format("# plan {}{}: {} points x {} replicas x {} steps = {} runs "
                                "(seeds: {}, base seed {})\n",
                                plan.source.string(), plan.name.empty() ? "" : " (" + plan.name + ")",
                                points, plan.replicas, plan.chain.size(), runs.size(),
                                seed_mode_name(plan.seed_mode), plan.seed);
  std::vector<std::string> header = {"index", "id", "point", "replica", "step", "protocol", "seed",
                                     "from"};
  for (const auto& axis : plan.axes)
    for (const auto& name : axis.params()) header.push_back(name);
  std::vector<std::vector<std::string>> rows;
  for (const auto& run : runs) {
    std::vector<std::string> row = {std::to_string(run.index),
                                    run.id,
                                    std::to_string(run.point),
                                    std::to_string(run.replica),
                                    run.step,
                                    run.config.string("run.protocol"),
                                    std::to_string(run.seed),
                                    run.upstream.empty() ? "-" : run.upstream};
    if (!run.when.empty()) {
      std::string w;
      for (const auto& s : run.when) w += (w.empty() ? "" : "|") + s;
      row.back() += " if " + w;
    }
    for (const auto& [name, v] : run.point_values) row.push_back(format_value(v));
    rows.push_back(std::move(row));
  }
  return out + format_text_table(header, rows, false);
}

std::string format_text_table(const std::vector<std::string>& header,
                              const std::vector<std::vector<std::string>>& rows, bool right_align) {
  std::vector<std::size_t> width(header.size());
  for (std::size_t c = 0; c < header.size(); ++c) width[c] = header[c].size();
  for (const auto& row : rows)
    for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  auto line = [&](const std::vector<std::string>& row) {
    std::string s;
    for (std::size_t c = 0; c < row.size(); ++c) {
      const std::string pad(width[c] - row[c].size(), ' ');
      const bool last = c + 1 == row.size();
      if (right_align && c > 0) s += pad + row[c];
      else s += row[c] + (last ? "" : pad);
      if (!last) s += "  ";
    }
    return s + "\n";
  };
  std::string out = line(header);
  for (const auto& row : rows) out += line(row);
  return out;
}

std::string format_plan_json(const Plan& plan, const std::vector<PlannedRun>& runs) {
  std::string out;
  (void)plan;
  for (const auto& run : runs) {
    nlohmann::ordered_json j;
    j["index"] = run.index;
    j["id"] = run.id;
    j["point"] = run.point;
    j["replica"] = run.replica;
    j["step"] = run.step;
    j["protocol"] = run.config.string("run.protocol");
    j["seed"] = run.seed;
    j["from"] = run.upstream.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(run.upstream);
    j["when"] = run.when;
    nlohmann::ordered_json params = nlohmann::ordered_json::object();
    for (const auto& assignment : run.point_values)  // no structured binding: clang 14
      std::visit([&](const auto& x) { params[assignment.first] = x; }, assignment.second);
    j["params"] = params;
    out += j.dump() + "\n";
  }
  return out;
}

}  // namespace shields::sweep
