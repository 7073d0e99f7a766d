#pragma once
// DIR/catalog.sqlite: one row per run of the plan (table `runs`), written by one process only (the
// local scheduler or MPI rank 0), in WAL mode, each change in its own transaction. The schema is
// documented in docs/sweep.md; column_table() below is its single source.
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "shields/sweep/plan.hpp"
#include "shields/sweep/report.hpp"

struct sqlite3;

namespace shields::sweep {

inline constexpr int kCatalogSchemaVersion = 1;

// Run states in the catalog.
inline constexpr const char* kPending = "pending";
inline constexpr const char* kRunning = "running";
inline constexpr const char* kDone = "done";
inline constexpr const char* kFailed = "failed";
inline constexpr const char* kSkipped = "skipped";

struct Column {
  std::string name;
  std::string type;  // SQLite type: TEXT, INTEGER, REAL
  std::string doc;
  std::string param;  // for parameter columns: the parameter's full name
  std::string result = {};  // for result columns: the field's path in summary.json (result_schema.hpp)
};

// Every column of `runs`, in table order: identity, parameters ([system], [model], [run]),
// state and results (the result schema's fields that have a column), bookkeeping.
const std::vector<Column>& column_table();

// The part of a catalog row the scheduler needs.
struct RunState {
  std::string id;
  std::string state;
  std::string status;  // the protocol's status, for done runs
};

class Catalog {
 public:
  // Opens DIR/catalog.sqlite; creates it (and the schema) when `create` is true and it is missing.
  static std::unique_ptr<Catalog> open(const std::filesystem::path& file, bool create,
                                       bool read_only = false);
  ~Catalog();
  Catalog(const Catalog&) = delete;
  Catalog& operator=(const Catalog&) = delete;

  // Records the plan: a new catalog gets every run as pending; an existing one must hold a subset
  // of the plan's runs with identical configurations (the plan may only add runs), else
  // shields::Error and nothing is changed. Returns the number of runs added.
  std::size_t sync_plan(const Plan& plan, const std::vector<PlannedRun>& runs,
                        const std::string& out_dir);

  // Failed and skipped runs back to pending (--retry-failed). Returns how many.
  std::size_t reset_failed();
  // Runs that failed on an I/O failure (exit status 5: a full disk) back to pending: every pass
  // retries them. Returns how many.
  std::size_t reset_io_failures();
  // Done runs whose <runs_dir>/<id>/summary.json is gone back to pending: a run is finished iff
  // its summary.json exists (docs/sweep.md), whatever the catalog says. Returns their ids.
  std::vector<std::string> reset_missing(const std::filesystem::path& runs_dir);
  // Runs not marked done whose summary.json exists (a run that finished while its catalog update
  // failed, on a full disk say) recorded as done from it. Returns their ids.
  std::vector<std::string> recover_finished(const std::filesystem::path& runs_dir);

  std::vector<RunState> states() const;

  void mark_running(const std::string& id, const std::string& host, const std::string& worker,
                    const std::string& started_at);
  // A finished attempt (Done, Failed or Interrupted -> pending). Returns the protocol status of a
  // done run (summary.json "status"), else empty.
  std::string record(const Report& report);
  // A run that will not run because its upstream run failed or ended with another status.
  void mark_skipped(const std::string& id, const std::string& reason);

  // Session log (table `sessions`).
  std::int64_t begin_session(const std::string& host, int ranks, int slots,
                             const std::string& command);
  void end_session(std::int64_t session, const std::string& outcome, int done, int failed);

  sqlite3* handle() const { return db_; }

 private:
  explicit Catalog(sqlite3* db) : db_(db) {}
  // Refuses a catalog whose meta.schema_version is not this shields' (shields::Error); false when
  // it has none yet.
  bool check_schema_version(const std::filesystem::path& file) const;
  void exec(const std::string& sql) const;
  sqlite3* db_ = nullptr;
};

// `shields catalog DIR --csv`: the runs table as CSV (header line; NULL as an empty field).
void export_csv(const std::filesystem::path& out_dir, std::ostream& os, bool with_blobs);
// `shields catalog DIR`: counts by state and status, and the failed runs with their errors.
std::string catalog_summary(const std::filesystem::path& out_dir);

// SUM(cpu_seconds) over every run of the catalog: the CPU a sweep has spent, resumes included.
double catalog_cpu_seconds(const std::filesystem::path& out_dir);

// Refuses (shields::Error) a catalog file that is not a regular file holding an SQLite database
// (its 16-byte header), before anything else is opened or made.
void check_catalog_file(const std::filesystem::path& file);

// Refuses (shields::Error) a catalog whose runs table holds, in a column of type REAL or INTEGER,
// a value that is not a number or NULL (the text 'nan' a hand edit or another tool put there,
// which a reader would take for 0), naming the run and the column. One scan of the table.
void check_numeric_columns(const Catalog& catalog, const std::filesystem::path& file);

// What `shields analyze` and Python's shields.analyze check of each sweep directory before the
// analysis reads it: its catalog opens as `shields catalog` opens it (a regular SQLite file of
// this schema version, complete) and its numeric columns hold numbers.
void check_catalog_for_reading(const std::filesystem::path& out_dir);

// Path of the catalog in a sweep directory.
std::filesystem::path catalog_path(const std::filesystem::path& out_dir);

}  // namespace shields::sweep
