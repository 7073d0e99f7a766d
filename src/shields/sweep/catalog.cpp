#include "shields/sweep/catalog.hpp"
#include "shields/sqlite/read_only.hpp"

#include <sqlite3.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "shields/model/error.hpp"
#include "shields/model/result_schema.hpp"
#include "shields/trajectory/durable_file.hpp"
#include "shields/version.hpp"

namespace shields::sweep {

namespace {

using nlohmann::json;

bool is_param_section(const std::string& s) {
  return s == "system" || s == "model" || s == "fluid" || s == "run";
}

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

// The catalog column of a result field (result_schema.hpp).
Column result_column(const ResultField& f) {
  std::string doc = f.meaning + " (summary.json `" + f.path + "`";
  if (f.unit != "-" && f.unit != "1") doc += ", " + f.unit;
  if (f.protocols != "all") doc += "; protocol " + f.protocols;
  doc += ")";
  return {f.column, f.type, doc, "", f.path};
}

std::vector<Column> build_columns() {
  std::vector<Column> c = {
      {"id", "TEXT", "run id: p<12 hex digits of the point hash>-r<replica>-<step>; also the "
                     "directory name under runs/", ""},
      {"plan_index", "INTEGER", "position in the expanded plan (points x replicas x steps)", ""},
      {"point", "INTEGER", "ordinal of the point (cartesian product of the axes, first axis "
                           "slowest); may change when points are added", ""},
      {"point_hash", "TEXT", "64-bit FNV-1a hash of the point's axis assignments (hex)", ""},
      {"replica", "INTEGER", "replica index, 0-based", ""},
      {"step", "TEXT", "chain step name", ""},
      {"step_index", "INTEGER", "position of the step in the chain", ""},
      {"upstream", "TEXT", "id of the run whose final state this run starts from (NULL: none)", ""},
      {"upstream_when", "TEXT", "required protocol status of the upstream run, '|'-separated "
                                "(NULL: any)", ""},
      {"axes", "TEXT", "the point's axis values, a JSON object keyed by parameter name", ""},
  };
  // State, then the result columns of the schema (status first), then bookkeeping with the
  // schema's timing columns.
  std::vector<Column> tail = {{"state", "TEXT", "pending | running | done | failed | skipped", ""},
                              result_column(*result_field("status"))};
  tail.push_back({"error", "TEXT", "why a run failed or was skipped (the end of its stderr.log)", ""});
  tail.push_back({"exit_code", "INTEGER",
                  "exit status of the last `shields run` (0 finished, 2 bad input, 3 interrupted, "
                  "4 numerical failure; 128+N killed by signal N)",
                  ""});
  for (const auto& f : result_schema())
    if (!f.column.empty() && f.deterministic && f.path != "status") tail.push_back(result_column(f));
  tail.push_back({"output", "TEXT", "the run directory, relative to DIR", ""});
  for (const auto& f : result_schema())
    if (!f.column.empty() && !f.deterministic) tail.push_back(result_column(f));
  const std::vector<Column> bookkeeping = {
      {"elapsed_seconds", "REAL", "wall seconds the sweep spent on the run, all attempts", ""},
      {"cpu_seconds", "REAL", "CPU seconds (user + system) of the run's `shields run` processes, "
                              "all attempts: its actual cost in core-seconds", ""},
      {"attempts", "INTEGER", "times the run was handed to a worker", ""},
      {"resumes", "INTEGER", "times it was resumed from a checkpoint", ""},
      {"started_at", "TEXT", "UTC start of the last attempt (ISO 8601)", ""},
      {"finished_at", "TEXT", "UTC end (ISO 8601)", ""},
      {"host", "TEXT", "host name of the worker that ran it", ""},
      {"worker", "TEXT", "worker: local.<slot> or rank<r>.<slot>", ""},
      {"version", "TEXT", "shields version that ran it", ""},
      {"config", "TEXT", "the resolved configuration (TOML, every parameter)", ""},
      {"summary", "TEXT", "the run's summary.json", ""},
  };
  tail.insert(tail.end(), bookkeeping.begin(), bookkeeping.end());
  // Parameter columns take the bare key unless it is taken by a fixed column.
  std::set<std::string> names;
  for (const auto& col : c) names.insert(col.name);
  for (const auto& col : tail) names.insert(col.name);
  for (const auto& p : parameter_table()) {
    if (!is_param_section(p.section)) continue;
    std::string name = p.key;
    if (names.count(name)) name = p.section + "_" + p.key;
    names.insert(name);
    std::string type = "TEXT";
    if (p.kind == ParamKind::Int || p.kind == ParamKind::Bool) type = "INTEGER";
    if (p.kind == ParamKind::Real) type = "REAL";
    std::string doc = "parameter " + p.name() + ": " + p.doc;
    if (p.name() == "system.seed") doc = "parameter system.seed: the run's derived seed";
    if (p.name() == "run.start_from")
      doc = "parameter run.start_from as planned (a chained run's start is `upstream`)";
    c.push_back({name, type, doc, p.name()});
  }
  c.insert(c.end(), tail.begin(), tail.end());
  return c;
}

// A failure of SQLite: the disk or the file system (full, read-only, unreadable) is an I/O failure
// (IoError, exit 5: README "Failure behaviour"), anything else a bad catalog (Error, exit 2).
[[noreturn]] void catalog_failure(sqlite3* db, int rc, const std::string& what) {
  const int primary = rc & 0xff;
  const std::string message = fmt::format("catalog: {}{}", db ? sqlite3_errmsg(db) : sqlite3_errstr(rc), what);
  if (primary == SQLITE_FULL || primary == SQLITE_IOERR || primary == SQLITE_READONLY ||
      primary == SQLITE_CANTOPEN || primary == SQLITE_NOMEM)
    throw IoError(message + (primary == SQLITE_FULL ? " (the disk is full)" : ""));
  throw Error(message);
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

// RAII prepared statement.
class Stmt {
 public:
  Stmt(sqlite3* db, const std::string& sql) : db_(db) {
    if (const int rc = sqlite3_prepare_v2(db, sql.c_str(), -1, &s_, nullptr); rc != SQLITE_OK)
      catalog_failure(db, rc, fmt::format(" (in: {})", sql.substr(0, 120)));
  }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  sqlite3_stmt* get() { return s_; }
  void bind(int i, const std::string& v) {
    sqlite3_bind_text(s_, i, v.c_str(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  }
  void bind(int i, const char* v) { bind(i, std::string(v)); }
  void bind(int i, double v) {
    if (std::isfinite(v)) sqlite3_bind_double(s_, i, v);
    else if (std::isnan(v)) sqlite3_bind_null(s_, i);
    else sqlite3_bind_double(s_, i, v);  // SQLite stores +-Inf
  }
  void bind(int i, std::int64_t v) { sqlite3_bind_int64(s_, i, v); }
  void bind(int i, int v) { sqlite3_bind_int64(s_, i, v); }
  void bind_null(int i) { sqlite3_bind_null(s_, i); }
  void bind_value(int i, const ParamValue& v) {
    std::visit(
        [&](const auto& x) {
          using T = std::decay_t<decltype(x)>;
          if constexpr (std::is_same_v<T, bool>) bind(i, std::int64_t{x ? 1 : 0});
          else if constexpr (std::is_same_v<T, std::int64_t>) bind(i, x);
          else if constexpr (std::is_same_v<T, double>) bind(i, x);
          else if constexpr (std::is_same_v<T, std::string>) bind(i, x);
          else bind(i, format_value(v));
        },
        v);
  }
  // Binds a JSON number or null.
  void bind_json(int i, const json* j) {
    if (!j || j->is_null()) bind_null(i);
    else if (j->is_number_integer()) bind(i, j->get<std::int64_t>());
    else if (j->is_number()) bind(i, j->get<double>());
    else if (j->is_string()) bind(i, j->get<std::string>());
    else bind(i, j->dump());
  }
  bool step() {
    int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    catalog_failure(db_, rc, "");
  }
  std::string text(int col) {
    const unsigned char* t = sqlite3_column_text(s_, col);
    return t ? reinterpret_cast<const char*>(t) : "";
  }
  bool null(int col) { return sqlite3_column_type(s_, col) == SQLITE_NULL; }

 private:
  sqlite3* db_;
  sqlite3_stmt* s_ = nullptr;
};

class Transaction {
 public:
  explicit Transaction(sqlite3* db) : db_(db) { run("BEGIN IMMEDIATE"); }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  void commit() {
    run("COMMIT");
    done_ = true;
  }

 private:
  void run(const char* sql) {
    if (const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, nullptr); rc != SQLITE_OK)
      catalog_failure(db_, rc, fmt::format(" (in: {})", sql));
  }
  sqlite3* db_;
  bool done_ = false;
};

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

const std::vector<Column>& column_table() {
  static const std::vector<Column> table = build_columns();
  return table;
}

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

void export_csv(const std::filesystem::path& out_dir, std::ostream& os, bool with_blobs) {
  auto cat = Catalog::open(catalog_path(out_dir), false, true);
  std::vector<std::string> cols;
  for (const auto& c : column_table())
    if (with_blobs || (c.name != "config" && c.name != "summary")) cols.push_back(c.name);
  std::string sql = "SELECT ";
  for (const auto& c : cols) sql += c + ", ";
  sql.resize(sql.size() - 2);
  sql += " FROM runs ORDER BY plan_index";
  Stmt s(cat->handle(), sql);
  auto field = [](const std::string& v) {
    if (v.find_first_of(",\"\n\r") == std::string::npos) return v;
    std::string q = "\"";
    for (char c : v) {
      if (c == '"') q += '"';
      q += c;
    }
    return q + "\"";
  };
  for (std::size_t i = 0; i < cols.size(); ++i) os << (i ? "," : "") << cols[i];
  os << "\n";
  while (s.step()) {
    for (std::size_t i = 0; i < cols.size(); ++i) {
      if (i) os << ",";
      const int c = static_cast<int>(i);
      switch (sqlite3_column_type(s.get(), c)) {
        case SQLITE_NULL: break;
        case SQLITE_INTEGER: os << sqlite3_column_int64(s.get(), c); break;
        case SQLITE_FLOAT: {
          double v = sqlite3_column_double(s.get(), c);
          if (std::isinf(v)) os << (v > 0 ? "inf" : "-inf");
          else os << fmt::format("{}", v);
          break;
        }
        default: os << field(s.text(c)); break;
      }
    }
    os << "\n";
  }
}

std::string catalog_summary(const std::filesystem::path& out_dir) {
  auto cat = Catalog::open(catalog_path(out_dir), false, true);
  std::string out = fmt::format("catalog {}\n", catalog_path(out_dir).string());
  {
    Stmt s(cat->handle(), "SELECT value FROM meta WHERE key='plan_file'");
    if (s.step()) out += fmt::format("plan: {}\n", s.text(0));
  }
  int total = 0;
  {
    Stmt s(cat->handle(), "SELECT state, COUNT(*) FROM runs GROUP BY state ORDER BY state");
    std::string line;
    while (s.step()) {
      int n = sqlite3_column_int(s.get(), 1);
      total += n;
      line += fmt::format("  {}: {}\n", s.text(0), n);
    }
    out += fmt::format("runs: {}\n{}", total, line);
  }
  {
    // A run is finished iff its summary.json exists (docs/sweep.md): done runs whose file is gone
    // are counted apart, as the next `shields sweep` will run them again.
    Stmt s(cat->handle(), "SELECT id FROM runs WHERE state='done' ORDER BY plan_index");
    std::vector<std::string> missing;
    std::error_code ec;
    while (s.step())
      if (!std::filesystem::exists(out_dir / "runs" / s.text(0) / "summary.json", ec))
        missing.push_back(s.text(0));
    if (!missing.empty())
      out += fmt::format("  of the done runs, {} have no summary.json (first: {}): the next "
                         "`shields sweep` runs them again\n",
                         missing.size(), missing.front());
  }
  {
    Stmt s(cat->handle(), "SELECT step, protocol, status, COUNT(*) FROM runs WHERE state='done' "
                          "GROUP BY step, protocol, status ORDER BY MIN(step_index), status");
    bool any = false;
    while (s.step()) {
      if (!any) out += "done by step and status:\n", any = true;
      out += fmt::format("  {} (protocol {}): {} {}\n", s.text(0), s.text(1), s.text(2),
                         sqlite3_column_int(s.get(), 3));
    }
  }
  {
    Stmt s(cat->handle(), "SELECT id, state, error FROM runs WHERE state IN ('failed','skipped') "
                          "ORDER BY plan_index LIMIT 20");
    bool any = false;
    while (s.step()) {
      if (!any) out += "failed and skipped runs:\n", any = true;
      out += fmt::format("  {} {}: {}\n", s.text(0), s.text(1), s.text(2));
    }
  }
  return out;
}

}  // namespace shields::sweep
