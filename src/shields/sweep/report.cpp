#include "shields/sweep/report.hpp"

#include <chrono>
#include <ctime>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace shields::sweep {

using nlohmann::json;

std::string to_json(const Task& t) {
  return json{{"id", t.id},
              {"run_dir", t.run_dir},
              {"config_toml", t.config_toml},
              {"start_from", t.start_from}}
      .dump();
}

Task task_from_json(const std::string& text) {
  json j = json::parse(text);
  Task t;
  t.id = j.at("id").get<std::string>();
  t.run_dir = j.at("run_dir").get<std::string>();
  t.config_toml = j.at("config_toml").get<std::string>();
  t.start_from = j.at("start_from").get<std::string>();
  return t;
}

const char* outcome_name(Outcome o) {
  switch (o) {
    case Outcome::Done: return "done";
    case Outcome::Failed: return "failed";
    case Outcome::Interrupted: return "interrupted";
  }
  return "?";
}

std::string to_json(const Report& r) {
  return json{{"id", r.id},
              {"outcome", static_cast<int>(r.outcome)},
              {"exit_code", r.exit_code},
              {"error", r.error},
              {"summary", r.summary},
              {"elapsed", r.elapsed},
              {"cpu_seconds", r.cpu_seconds},
              {"spawned", r.spawned},
              {"resumed", r.resumed},
              {"host", r.host},
              {"worker", r.worker},
              {"started_at", r.started_at},
              {"finished_at", r.finished_at}}
      .dump();
}

Report report_from_json(const std::string& text) {
  json j = json::parse(text);
  Report r;
  r.id = j.at("id").get<std::string>();
  r.outcome = static_cast<Outcome>(j.at("outcome").get<int>());
  r.exit_code = j.at("exit_code").get<int>();
  r.error = j.at("error").get<std::string>();
  r.summary = j.at("summary").get<std::string>();
  r.elapsed = j.at("elapsed").get<double>();
  r.cpu_seconds = j.at("cpu_seconds").get<double>();
  r.spawned = j.at("spawned").get<int>();
  r.resumed = j.at("resumed").get<int>();
  r.host = j.at("host").get<std::string>();
  r.worker = j.at("worker").get<std::string>();
  r.started_at = j.at("started_at").get<std::string>();
  r.finished_at = j.at("finished_at").get<std::string>();
  return r;
}

std::string utc_now() {
  std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace shields::sweep
