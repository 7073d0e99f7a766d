// sweep/catalog.cpp: a run is finished iff its summary.json exists, whatever the catalog says; a
// catalog is opened read-only by its readers and refused when it is not this shields' catalog.
#include <gtest/gtest.h>

#include <sqlite3.h>

#include "reliability.hpp"

namespace fs = std::filesystem;
using shields::test::contains;

namespace {

// A finished sweep `name` of small runs over Θ = `thetas` ("[0.1, 0.2]"; empty: one run): its
// directory, the command that runs it again, and its run directories in id order.
struct FinishedSweep {
  fs::path out;
  std::string command;
  std::vector<fs::path> runs;
};

FinishedSweep finished_sweep(const std::string& name, const std::string& thetas) {
  const auto plan = shields::test::write_config(
      name + "_plan",
      "[system]\nn = 20\nwidth = 8.0\n[model]\nstiffness = 1000.0\n[run]\nt_max = 0.5\n" +
          (thetas.empty() ? std::string()
                          : "[[axis]]\nparam = \"model.theta\"\nvalues = " + thetas + "\n"));
  FinishedSweep s;
  s.out = shields::test::fresh_dir(name + "_sweep");
  s.command = "sweep " + plan.string() + " --out " + s.out.string() + " -j 2 --no-mpi";
  EXPECT_EQ(shields::test::shields_cli(s.command + " --quiet"), 0);
  for (const auto& e : fs::directory_iterator(s.out / "runs")) s.runs.push_back(e.path());
  std::sort(s.runs.begin(), s.runs.end());
  return s;
}

// Runs `sql` on the sweep's catalog through the sqlite3 library.
void catalog_sql(const fs::path& out, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((out / "catalog.sqlite").c_str(), &db), SQLITE_OK);
  EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
  sqlite3_close(db);
}

}  // namespace

TEST(ReliabilityCatalog, RerunRunsWhoseSummaryOrDirectoryIsGone) {
  const auto [out, sweep, runs] = finished_sweep("rerun", "[0.1, 0.2, 0.3]");
  ASSERT_EQ(runs.size(), 3u);
  fs::remove(runs[0] / "summary.json");
  fs::remove_all(runs[2]);
  std::string err;
  ASSERT_EQ(shields::test::shields_cli(sweep, &err), 0);
  EXPECT_TRUE(contains(err, "2 run(s) marked done have no summary.json")) << err;
  for (const auto& r : runs) EXPECT_TRUE(fs::exists(r / "summary.json")) << r;
  // Nothing missing: nothing rerun.
  ASSERT_EQ(shields::test::shields_cli(sweep, &err), 0);
  EXPECT_FALSE(contains(err, "no summary.json")) << err;
}

TEST(ReliabilityCatalog, AFinishedRunWhoseUpdateFailedAndAnIoFailureAreTakenUpOnTheNextPass) {
  const auto [out, sweep, runs] = finished_sweep("recover", "[0.1, 0.2]");
  ASSERT_EQ(runs.size(), 2u);
  // As a full disk leaves them: run 0 finished (summary.json) but recorded failed with exit 0;
  // run 1 failed on an I/O failure (exit 5) without its summary.
  catalog_sql(out, "UPDATE runs SET state='failed', exit_code=0, error='catalog: database or disk "
                   "is full' WHERE id='" + runs[0].filename().string() + "'");
  fs::remove(runs[1] / "summary.json");
  catalog_sql(out, "UPDATE runs SET state='failed', exit_code=5, error='I/O failure' WHERE id='" +
                       runs[1].filename().string() + "'");
  const auto mtime = fs::last_write_time(runs[0] / "summary.json");
  std::string err;
  ASSERT_EQ(shields::test::shields_cli(sweep, &err), 0) << err;  // no --retry-failed needed
  EXPECT_TRUE(contains(err, "1 run(s) finished without their catalog update")) << err;
  EXPECT_TRUE(contains(err, "1 failed reset")) << err;
  EXPECT_EQ(fs::last_write_time(runs[0] / "summary.json"), mtime);  // not run again
  EXPECT_TRUE(fs::exists(runs[1] / "summary.json"));
  ASSERT_EQ(shields::test::shields_cli("catalog " + out.string() + " > " + out.string() + ".txt"), 0);
  EXPECT_FALSE(contains(shields::test::read_text(out.string() + ".txt"), "failed"));
}

TEST(ReliabilityCatalog, ACatalogOfAnotherSchemaVersionIsRefusedByReadersAndTheSweep) {
  const auto [out, sweep, runs] = finished_sweep("schema", "");
  catalog_sql(out, "UPDATE meta SET value='99' WHERE key='schema_version'");
  std::string err;
  for (const std::string& cmd :
       {"catalog " + out.string(), "catalog --csv " + out.string(), sweep}) {
    EXPECT_EQ(shields::test::shields_cli(cmd, &err), shields::exit_bad_input) << cmd;
    EXPECT_TRUE(contains(err, "has schema version 99, newer than this shields' 1")) << err;
  }
}

TEST(ReliabilityCatalog, TheSummaryCountsDoneRunsWhoseFilesAreGoneApart) {
  const auto [out, sweep, runs] = finished_sweep("gone", "");
  for (const auto& r : runs) fs::remove_all(r);
  ASSERT_EQ(shields::test::shields_cli("catalog " + out.string() + " > " + out.string() + ".txt"), 0);
  EXPECT_TRUE(contains(shields::test::read_text(out.string() + ".txt"),
                       "of the done runs, 1 have no summary.json"));
}

// Issue 37, group 8: analyze accepted schema_version 2, which catalog and sweep refuse; and after a
// full disk while a sweep created its catalog (no meta table), catalog and analyze said "no such
// table: meta". analyze opens each catalog as `shields catalog` does first.
TEST(ReliabilityCatalog, AnalyzeRefusesWhatCatalogRefuses) {
  const auto [out, sweep, runs] = finished_sweep("schema2", "");
  catalog_sql(out, "UPDATE meta SET value='2' WHERE key='schema_version'");
  std::string err;
  for (const std::string& cmd : {"catalog " + out.string(), "analyze " + out.string()}) {
    EXPECT_EQ(shields::test::shields_cli(cmd, &err), shields::exit_bad_input) << cmd;
    EXPECT_TRUE(contains(err, "has schema version 2")) << cmd << ": " << err;
  }
  EXPECT_FALSE(fs::exists(out / "analysis"));
  catalog_sql(out, "DROP TABLE meta");
  for (const std::string& cmd : {"catalog " + out.string(), "analyze " + out.string()}) {
    EXPECT_EQ(shields::test::shields_cli(cmd, &err), shields::exit_bad_input) << cmd;
    EXPECT_TRUE(contains(err, "is incomplete: it has no meta table")) << cmd << ": " << err;
    EXPECT_FALSE(contains(err, "no such table")) << err;
  }
}

// Issue 37, group 8: a Θ stored as the text 'nan' was read by analyze as 0, silently; it is
// refused naming the run and the column, before anything is written.
TEST(ReliabilityCatalog, AnalyzeRefusesTextInANumericColumn) {
  const auto [out, sweep, runs] = finished_sweep("nan_text", "[0.1, 0.2]");
  catalog_sql(out, "UPDATE runs SET theta = 'nan' WHERE rowid = 1");
  std::string err;
  EXPECT_EQ(shields::test::shields_cli("analyze " + out.string(), &err), shields::exit_bad_input);
  EXPECT_TRUE(contains(err, "column theta holds the text 'nan', not a number")) << err;
  EXPECT_FALSE(fs::exists(out / "analysis"));
  catalog_sql(out, "UPDATE runs SET theta = 0.1 WHERE rowid = 1");
  EXPECT_EQ(shields::test::shields_cli("analyze " + out.string() + " -q", &err), 0) << err;
}
