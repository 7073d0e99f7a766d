#include "shields/sweep/catalog.hpp"
#include "shields/sqlite/read_only.hpp"
#include "shields/sweep/catalog_statement.hpp"

#include <sqlite3.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "shields/base/error.hpp"
#include "shields/model/result_schema.hpp"
#include "shields/base/durable_file.hpp"
#include "shields/version.hpp"

namespace shields::sweep {

namespace {

using nlohmann::json;

// The node at a '.'-separated path of a summary.json, or nullptr.
const json* find_path(const json& j, const std::string& path) {
  const json* node = &j;
  std::size_t from = 0;
  while (from <= path.size()) {
    const std::size_t dot = std::min(path.find('.', from), path.size());
    if (!node->is_object()) return nullptr;
    const auto it = node->find(path.substr(from, dot - from));
    if (it == node->end()) return nullptr;
    node = &*it;
    from = dot + 1;
  }
  return node;
}

sqlite3* open_database(const std::filesystem::path& file, const std::string& name, int flags) {
  sqlite3* db = nullptr;
  if (const int rc = sqlite3_open_v2(name.c_str(), &db, flags, nullptr); rc != SQLITE_OK) {
    const std::string msg = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    const std::string text = fmt::format("cannot open catalog '{}': {}", file.string(), msg);
    if ((rc & 0xff) == SQLITE_CANTOPEN || (rc & 0xff) == SQLITE_IOERR) throw IoError(text);
    throw Error(text);
  }
  return db;
}

std::string json_axes(const PlannedRun& run) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  // Not a structured binding: clang 14 (the fuzz build) cannot capture one in a lambda.
  for (const auto& assignment : run.point_values) {
    const std::string& name = assignment.first;
    std::visit([&](const auto& x) { j[name] = x; }, assignment.second);
  }
  return j.dump();
}

std::string join_when(const std::vector<std::string>& when) {
  std::string s;
  for (const auto& w : when) s += (s.empty() ? "" : "|") + w;
  return s;
}

// The first parameter whose value differs, as "name: old -> new"; empty if the same.
std::string config_difference(const std::string& stored, const ParamSet& now,
                              const std::string& id) {
  if (stored == now.to_toml()) return "";
  ParamSet old;
  try {
    old = ParamSet::from_toml_string(stored, "catalog config of " + id);
  } catch (const Error& e) {
    return fmt::format("its stored configuration no longer parses ({})", e.what());
  }
  for (const auto& p : parameter_table()) {
    auto a = format_value(old.value(p.name()));
    auto b = format_value(now.value(p.name()));
    if (a != b) return fmt::format("{} was {}, the plan now gives {}", p.name(), a, b);
  }
  return "";
}

}  // namespace

void check_catalog_file(const std::filesystem::path& file) {
  check_input_file(file, "catalog");
  std::ifstream in(file, std::ios::binary);
  char head[16] = {};
  in.read(head, sizeof head);
  if (in.gcount() != 0 && std::string_view(head, 16) != std::string_view("SQLite format 3\0", 16))
    throw Error(fmt::format("catalog '{}' is not an SQLite database (its header is not \"SQLite "
                            "format 3\")",
                            file.string()));
}

void check_numeric_columns(const Catalog& catalog, const std::filesystem::path& file) {
  std::set<std::string> present;
  {
    Stmt s(catalog.handle(), "PRAGMA table_info(runs)");
    while (s.step()) present.insert(s.text(1));
  }
  std::vector<std::string> numeric;
  for (const auto& c : column_table())
    if ((c.type == "REAL" || c.type == "INTEGER") && present.count(c.name)) numeric.push_back(c.name);
  if (numeric.empty()) return;
  auto not_a_number = [](const std::string& col) {
    return fmt::format("typeof(\"{}\") NOT IN ('real', 'integer', 'null')", col);
  };
  std::string where;
  for (const auto& col : numeric) where += (where.empty() ? "" : " OR ") + not_a_number(col);
  Stmt s(catalog.handle(), "SELECT id FROM runs WHERE " + where + " LIMIT 1");
  if (!s.step()) return;
  const std::string id = s.text(0);
  for (const auto& col : numeric) {
    Stmt v(catalog.handle(), fmt::format("SELECT typeof(\"{0}\"), CAST(\"{0}\" AS TEXT) FROM runs "
                                         "WHERE id = ? AND {1}",
                                         col, not_a_number(col)));
    v.bind(1, id);
    if (v.step())
      throw Error(fmt::format("catalog '{}': run {}: column {} holds the {} '{}', not a number "
                              "(a catalog shields wrote holds a number or NULL there)",
                              file.string(), id, col, v.text(0), v.text(1)));
  }
}

void check_catalog_for_reading(const std::filesystem::path& out_dir) {
  const auto file = catalog_path(out_dir);
  const auto catalog = Catalog::open(file, false, true);
  check_numeric_columns(*catalog, file);
}

std::filesystem::path catalog_path(const std::filesystem::path& out_dir) {
  return out_dir / "catalog.sqlite";
}

std::unique_ptr<Catalog> Catalog::open(const std::filesystem::path& file, bool create,
                                       bool read_only) {
  std::error_code ec;
  const bool exists = std::filesystem::exists(file, ec);
  if (!exists && !create)
    throw Error(fmt::format("no catalog at '{}' (is this a sweep directory?)", file.string()));
  if (exists) check_catalog_file(file);
  if (read_only) {
    // A reader writes nothing (shields/sqlite/read_only.hpp).
    const sqlite::ReadOnly opened = sqlite::open_read_only(file);
    if (!opened.db) {
      const std::string text = fmt::format("cannot open catalog '{}': {}", file.string(), opened.message);
      if ((opened.rc & 0xff) == SQLITE_CANTOPEN || (opened.rc & 0xff) == SQLITE_IOERR) throw IoError(text);
      throw Error(text);
    }
    std::unique_ptr<Catalog> cat(new Catalog(opened.db));
    if (opened.rc != SQLITE_OK) catalog_failure(opened.db, opened.rc, fmt::format(" ('{}')", file.string()));
    {
      // A catalog whose creation was cut short (a full disk while a sweep made it) has no meta
      // table: say so, not SQLite's "no such table".
      Stmt meta(opened.db, "SELECT 1 FROM sqlite_master WHERE type='table' AND name='meta'");
      if (!meta.step())
        throw Error(fmt::format("catalog '{}' is incomplete: it has no meta table (its sweep "
                                "stopped while creating it?); run the sweep again to complete it",
                                file.string()));
    }
    cat->check_schema_version(file);
    return cat;
  }
  sqlite3* db = open_database(file, file.string(), SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  std::unique_ptr<Catalog> cat(new Catalog(db));
  sqlite3_busy_timeout(db, 30000);
  cat->exec("PRAGMA journal_mode=WAL");
  cat->exec("PRAGMA synchronous=NORMAL");
  cat->exec("PRAGMA foreign_keys=ON");
  cat->exec("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT)");
  cat->exec(
      "CREATE TABLE IF NOT EXISTS sessions (session INTEGER PRIMARY KEY AUTOINCREMENT, "
      "started_at TEXT, finished_at TEXT, host TEXT, ranks INTEGER, slots INTEGER, command TEXT, "
      "version TEXT, outcome TEXT, done INTEGER, failed INTEGER)");
  std::string create_runs = "CREATE TABLE IF NOT EXISTS runs (";
  for (const auto& c : column_table()) {
    create_runs += c.name + " " + c.type;
    if (c.name == "id") create_runs += " PRIMARY KEY";
    create_runs += ", ";
  }
  create_runs.resize(create_runs.size() - 2);
  create_runs += ")";
  cat->exec(create_runs);
  cat->exec("CREATE INDEX IF NOT EXISTS runs_state ON runs(state)");
  // A parameter added to the table since the catalog was made: add its column.
  std::set<std::string> have;
  {
    Stmt s(db, "PRAGMA table_info(runs)");
    while (s.step()) have.insert(s.text(1));
  }
  for (const auto& c : column_table())
    if (!have.count(c.name)) cat->exec(fmt::format("ALTER TABLE runs ADD COLUMN {} {}", c.name, c.type));
  if (!cat->check_schema_version(file)) {
    Stmt ins(db, "INSERT INTO meta(key, value) VALUES ('schema_version', ?), ('created_at', ?), "
                 "('created_by', ?)");
    ins.bind(1, std::to_string(kCatalogSchemaVersion));
    ins.bind(2, utc_now());
    ins.bind(3, std::string("shields ") + shields::version);
    ins.step();
  }
  return cat;
}

bool Catalog::check_schema_version(const std::filesystem::path& file) const {
  Stmt s(db_, "SELECT value FROM meta WHERE key='schema_version'");
  if (!s.step()) return false;
  const std::string text = s.text(0);
  int version = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), version);
  if (ec != std::errc{} || end != text.data() + text.size() || version < 1)
    throw Error(fmt::format("catalog '{}': schema_version '{}' is not a version number",
                            file.string(), text));
  if (version != kCatalogSchemaVersion)
    throw Error(fmt::format("catalog '{}' has schema version {}, {} than this shields' {}",
                            file.string(), version,
                            version > kCatalogSchemaVersion ? "newer" : "older",
                            kCatalogSchemaVersion));
  return true;
}

Catalog::~Catalog() {
  if (db_) sqlite3_close(db_);
}

void Catalog::exec(const std::string& sql) const {
  if (const int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, nullptr); rc != SQLITE_OK)
    catalog_failure(db_, rc, fmt::format(" (in: {})", sql.substr(0, 120)));
}

std::size_t Catalog::sync_plan(const Plan& plan, const std::vector<PlannedRun>& runs,
                               const std::string& out_dir) {
  Transaction tx(db_);
  struct Existing {
    std::string config, upstream, step, when;
    bool seen = false;
  };
  std::map<std::string, Existing> existing;
  {
    Stmt s(db_, "SELECT id, config, upstream, step, upstream_when FROM runs");
    while (s.step()) existing[s.text(0)] = {s.text(1), s.text(2), s.text(3), s.text(4)};
  }
  const std::string where = catalog_path(out_dir).string();
  auto refuse = [&](const std::string& why) {
    throw Error(fmt::format("{} was made by a different plan: {}. A plan may only add points, "
                            "replicas or steps to an existing sweep; write to a new --out "
                            "directory",
                            where, why));
  };
  std::vector<const PlannedRun*> added;
  for (const auto& run : runs) {
    auto it = existing.find(run.id);
    if (it == existing.end()) {
      added.push_back(&run);
      continue;
    }
    it->second.seen = true;
    if (it->second.step != run.step) refuse(fmt::format("run {} changed its step", run.id));
    if (it->second.upstream != run.upstream)
      refuse(fmt::format("run {} now starts from '{}' instead of '{}'", run.id, run.upstream,
                         it->second.upstream));
    if (it->second.when != join_when(run.when))
      refuse(fmt::format("run {} now requires upstream status '{}' instead of '{}'", run.id,
                         join_when(run.when), it->second.when));
    std::string diff = config_difference(it->second.config, run.config, run.id);
    if (!diff.empty()) refuse(fmt::format("run {}: {}", run.id, diff));
  }
  std::size_t missing = 0;
  std::string first_missing;
  for (const auto& [id, e] : existing)
    if (!e.seen) {
      if (!missing) first_missing = id;
      ++missing;
    }
  if (missing)
    refuse(fmt::format("{} run(s) of the catalog are not in the plan (first: {})", missing,
                       first_missing));

  // Insert the new runs.
  std::vector<std::string> cols = {"id", "plan_index", "point", "point_hash", "replica", "step",
                                   "step_index", "upstream", "upstream_when", "axes", "state",
                                   "output", "config", "attempts", "resumes", "elapsed_seconds",
                                   "cpu_seconds"};
  std::vector<std::pair<std::string, std::string>> param_cols;  // column, parameter
  for (const auto& c : column_table())
    if (!c.param.empty()) param_cols.emplace_back(c.name, c.param);
  std::string sql = "INSERT INTO runs (";
  std::string qs;
  for (const auto& c : cols) sql += c + ", ", qs += "?, ";
  for (const auto& [c, p] : param_cols) sql += c + ", ", qs += "?, ";
  sql.resize(sql.size() - 2);
  qs.resize(qs.size() - 2);
  sql += ") VALUES (" + qs + ")";
  Stmt ins(db_, sql);
  for (const PlannedRun* run : added) {
    sqlite3_reset(ins.get());
    sqlite3_clear_bindings(ins.get());
    int i = 1;
    ins.bind(i++, run->id);
    ins.bind(i++, static_cast<std::int64_t>(run->index));
    ins.bind(i++, static_cast<std::int64_t>(run->point));
    ins.bind(i++, fmt::format("{:016x}", run->point_hash));
    ins.bind(i++, run->replica);
    ins.bind(i++, run->step);
    ins.bind(i++, static_cast<std::int64_t>(run->step_index));
    if (run->upstream.empty()) ins.bind_null(i++); else ins.bind(i++, run->upstream);
    if (run->when.empty()) ins.bind_null(i++); else ins.bind(i++, join_when(run->when));
    ins.bind(i++, json_axes(*run));
    ins.bind(i++, kPending);
    ins.bind(i++, "runs/" + run->id);
    ins.bind(i++, run->config.to_toml());
    ins.bind(i++, 0);
    ins.bind(i++, 0);
    ins.bind(i++, 0.0);
    ins.bind(i++, 0.0);
    for (const auto& [c, p] : param_cols) ins.bind_value(i++, run->config.value(p));
    ins.step();
  }
  // Ordinals follow the current plan.
  {
    Stmt up(db_, "UPDATE runs SET plan_index=?, point=? WHERE id=?");
    for (const auto& run : runs) {
      sqlite3_reset(up.get());
      up.bind(1, static_cast<std::int64_t>(run.index));
      up.bind(2, static_cast<std::int64_t>(run.point));
      up.bind(3, run.id);
      up.step();
    }
  }
  {
    Stmt m(db_, "INSERT OR REPLACE INTO meta(key, value) VALUES ('plan_file', ?), ('plan_name', ?), "
                "('plan_text', ?), ('plan_runs', ?), ('plan_updated_at', ?)");
    m.bind(1, plan.source.string());
    m.bind(2, plan.name);
    m.bind(3, plan.text);
    m.bind(4, std::to_string(runs.size()));
    m.bind(5, utc_now());
    m.step();
  }
  tx.commit();
  return added.size();
}

std::size_t Catalog::reset_failed() {
  Transaction tx(db_);
  exec("UPDATE runs SET state='pending', error=NULL, exit_code=NULL, status=NULL "
       "WHERE state IN ('failed', 'skipped')");
  auto n = static_cast<std::size_t>(sqlite3_changes(db_));
  tx.commit();
  return n;
}

std::size_t Catalog::reset_io_failures() {
  Transaction tx(db_);
  exec(fmt::format("UPDATE runs SET state='pending', error=NULL, exit_code=NULL, status=NULL "
                   "WHERE state='failed' AND exit_code={}",
                   exit_io_failure));
  auto n = static_cast<std::size_t>(sqlite3_changes(db_));
  tx.commit();
  return n;
}

std::vector<std::string> Catalog::reset_missing(const std::filesystem::path& runs_dir) {
  std::vector<std::string> missing;
  {
    Stmt s(db_, "SELECT id FROM runs WHERE state='done' ORDER BY plan_index");
    std::error_code ec;
    while (s.step())
      if (!std::filesystem::exists(runs_dir / s.text(0) / "summary.json", ec))
        missing.push_back(s.text(0));
  }
  if (missing.empty()) return missing;
  Transaction tx(db_);
  Stmt up(db_, "UPDATE runs SET state='pending', error=NULL, exit_code=NULL, status=NULL "
               "WHERE id=?");
  for (const auto& id : missing) {
    up.bind(1, id);
    up.step();
    sqlite3_reset(up.get());
  }
  tx.commit();
  return missing;
}

std::vector<std::string> Catalog::recover_finished(const std::filesystem::path& runs_dir) {
  std::vector<std::string> candidates, recovered;
  {
    Stmt s(db_, "SELECT id FROM runs WHERE state NOT IN ('done', 'skipped') ORDER BY plan_index");
    std::error_code ec;
    while (s.step())
      if (std::filesystem::is_regular_file(runs_dir / s.text(0) / "summary.json", ec))
        candidates.push_back(s.text(0));
  }
  for (const auto& id : candidates) {
    std::ifstream in(runs_dir / id / "summary.json", std::ios::binary);
    Report r;
    r.id = id;
    r.outcome = Outcome::Done;
    r.exit_code = 0;
    r.summary.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    r.finished_at = utc_now();
    try {
      record(r);
      recovered.push_back(id);
    } catch (const IoError&) {
      throw;
    } catch (const Error&) {
      // A summary.json that does not parse is not a finished run: the sweep runs it.
    }
  }
  return recovered;
}

std::vector<RunState> Catalog::states() const {
  std::vector<RunState> out;
  Stmt s(db_, "SELECT id, state, status FROM runs ORDER BY plan_index");
  while (s.step()) out.push_back({s.text(0), s.text(1), s.text(2)});
  return out;
}

void Catalog::mark_running(const std::string& id, const std::string& host,
                           const std::string& worker, const std::string& started_at) {
  Stmt s(db_, "UPDATE runs SET state='running', host=?, worker=?, started_at=?, "
              "attempts=COALESCE(attempts,0)+1 WHERE id=?");
  s.bind(1, host);
  s.bind(2, worker);
  s.bind(3, started_at);
  s.bind(4, id);
  s.step();
}

void Catalog::mark_skipped(const std::string& id, const std::string& reason) {
  Stmt s(db_, "UPDATE runs SET state='skipped', error=?, finished_at=? WHERE id=?");
  s.bind(1, reason);
  s.bind(2, utc_now());
  s.bind(3, id);
  s.step();
}

std::string Catalog::record(const Report& r) {
  std::string status;
  Transaction tx(db_);
  if (r.outcome == Outcome::Interrupted) {
    Stmt s(db_, "UPDATE runs SET state='pending', exit_code=?, host=?, worker=?, "
                "elapsed_seconds=COALESCE(elapsed_seconds,0)+?, resumes=COALESCE(resumes,0)+?, "
                "cpu_seconds=COALESCE(cpu_seconds,0)+? WHERE id=?");
    s.bind(1, r.exit_code);
    s.bind(2, r.host);
    s.bind(3, r.worker);
    s.bind(4, r.elapsed);
    s.bind(5, r.resumed);
    s.bind(6, r.cpu_seconds);
    s.bind(7, r.id);
    s.step();
  } else if (r.outcome == Outcome::Failed) {
    Stmt s(db_, "UPDATE runs SET state='failed', status=NULL, error=?, exit_code=?, host=?, "
                "worker=?, finished_at=?, version=?, "
                "elapsed_seconds=COALESCE(elapsed_seconds,0)+?, resumes=COALESCE(resumes,0)+?, "
                "cpu_seconds=COALESCE(cpu_seconds,0)+? WHERE id=?");
    s.bind(1, r.error);
    s.bind(2, r.exit_code);
    s.bind(3, r.host);
    s.bind(4, r.worker);
    s.bind(5, r.finished_at);
    s.bind(6, shields::version);
    s.bind(7, r.elapsed);
    s.bind(8, r.resumed);
    s.bind(9, r.cpu_seconds);
    s.bind(10, r.id);
    s.step();
  } else {
    json j;
    try {
      j = json::parse(r.summary);
    } catch (const json::exception& e) {
      throw Error(fmt::format("run {}: summary.json does not parse: {}", r.id, e.what()));
    }
    if (const json* st = find_path(j, "status"); st && st->is_string())
      status = st->get<std::string>();
    // The result columns of the schema, each from its path in summary.json.
    std::vector<const Column*> results;
    std::string sql = "UPDATE runs SET state='done', error=NULL, exit_code=?, ";
    for (const auto& c : column_table())
      if (!c.result.empty()) sql += c.name + "=?, ", results.push_back(&c);
    sql += "host=?, worker=?, finished_at=?, version=?, summary=?, "
           "elapsed_seconds=COALESCE(elapsed_seconds,0)+?, resumes=COALESCE(resumes,0)+?, "
           "cpu_seconds=COALESCE(cpu_seconds,0)+? WHERE id=?";
    Stmt s(db_, sql);
    int i = 1;
    if (r.exit_code < 0) s.bind_null(i++); else s.bind(i++, r.exit_code);
    for (const Column* c : results) s.bind_json(i++, find_path(j, c->result));
    s.bind(i++, r.host);
    s.bind(i++, r.worker);
    s.bind(i++, r.finished_at);
    s.bind(i++, shields::version);
    s.bind(i++, r.summary);
    s.bind(i++, r.elapsed);
    s.bind(i++, r.resumed);
    s.bind(i++, r.cpu_seconds);
    s.bind(i++, r.id);
    s.step();
  }
  tx.commit();
  return status;
}

std::int64_t Catalog::begin_session(const std::string& host, int ranks, int slots,
                                    const std::string& command) {
  Stmt s(db_, "INSERT INTO sessions(started_at, host, ranks, slots, command, version, outcome) "
              "VALUES (?, ?, ?, ?, ?, ?, 'running')");
  s.bind(1, utc_now());
  s.bind(2, host);
  s.bind(3, ranks);
  s.bind(4, slots);
  s.bind(5, command);
  s.bind(6, shields::version);
  s.step();
  return sqlite3_last_insert_rowid(db_);
}

void Catalog::end_session(std::int64_t session, const std::string& outcome, int done,
                          int failed) {
  Stmt s(db_, "UPDATE sessions SET finished_at=?, outcome=?, done=?, failed=? WHERE session=?");
  s.bind(1, utc_now());
  s.bind(2, outcome);
  s.bind(3, done);
  s.bind(4, failed);
  s.bind(5, session);
  s.step();
}

}  // namespace shields::sweep
