#pragma once
// Shared helpers of the sweep tests: temporary directories, small plans that the real `shields`
// binary runs in a fraction of a second, child processes, and catalog queries.
#include <sqlite3.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "shields/base/error.hpp"
#include "shields/model/result_schema.hpp"
#include "shields/sweep/mpi.hpp"
#include "shields/sweep/plan.hpp"
#include "shields/sweep/sweep.hpp"

extern char** environ;

namespace sweep_test {

namespace fs = std::filesystem;

inline fs::path shields_binary() { return SHIELDS_BINARY; }
inline fs::path self_binary() { return fs::read_symlink("/proc/self/exe"); }

// A fresh directory under the system temp dir, removed at destruction.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    std::random_device rd;
    path_ = fs::temp_directory_path() /
            ("shields-sweep-" + tag + "-" + std::to_string(::getpid()) + "-" +
             std::to_string(rd() % 1000000));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    if (!std::getenv("SHIELDS_KEEP_TEST_DIRS")) fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  fs::path operator/(const std::string& s) const { return path_ / s; }

 private:
  fs::path path_;
};

inline void write_file(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
}

inline std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Tiny, fast beds: 20 grains in a period of 8 D_s, a soft contact (K = 1000) so that steps are
// few, a dense start so that protocol A settles in ~15 tau_s; protocol B ramps quickly.
inline std::string tiny_base(const std::string& output_extra = "") {
  return R"(
[system]
n = 20
width = 8.0
initial_fraction = 0.4

[model]
gamma = 2.0
stiffness = 1000.0

[run]
protocol = "A"
t_max = 40.0

[output]
timeseries_interval = 1.0
)" + output_extra + "\n";
}

// 3 theta values x 2 replicas x (A, then B from A when A stopped) = 12 runs.
inline std::string twelve_run_plan(const std::string& thetas = "[0.02, 0.05, 0.1]",
                                   const std::string& output_extra = "") {
  return tiny_base(output_extra) + R"(
[sweep]
name = "twelve"
replicas = 2
seed = 7

[[axis]]
param = "model.theta"
values = )" + thetas + R"(

[[chain]]
name = "A"
[chain.run]
protocol = "A"

[[chain]]
name = "B"
from = "A"
when = ["stopped"]
[chain.run]
protocol = "B"
ramp_fraction = 0.2
t_hold_max = 5.0
theta_max = 1.0
t_max = 100.0
)";
}

inline shields::sweep::SweepOptions options(const fs::path& plan, const fs::path& out, int jobs) {
  shields::sweep::SweepOptions o;
  o.plan = plan;
  o.out = out;
  o.jobs = jobs;
  o.quiet = true;
  o.executable = shields_binary();
  o.mpi = shields::sweep::MpiMode::Off;
  return o;
}

// The environment variable that turns test_sweep into a sweep driver (see driver.cpp).
inline std::string driver_spec(const fs::path& plan, const fs::path& out, int jobs,
                               const std::string& mpi) {
  return nlohmann::json{{"plan", plan.string()},
                        {"out", out.string()},
                        {"jobs", jobs},
                        {"executable", shields_binary().string()},
                        {"mpi", mpi}}
      .dump();
}

// Starts a process in its own process group; returns its pid.
inline pid_t spawn(const std::vector<std::string>& args, const std::vector<std::string>& extra_env,
                   const fs::path& log) {
  std::vector<std::string> env;
  for (char** e = environ; *e; ++e) env.emplace_back(*e);
  env.insert(env.end(), extra_env.begin(), extra_env.end());
  std::vector<char*> argv, envp;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  for (auto& e : env) envp.push_back(e.data());
  envp.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setpgroup(&attr, 0);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  pid_t pid = -1;
  int rc = posix_spawnp(&pid, argv[0], &fa, &attr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  return rc == 0 ? pid : -1;
}

inline int wait_exit(pid_t pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

// Runs a command to its end; returns its exit status, output appended to `log`.
inline int run_command(const std::vector<std::string>& args,
                       const std::vector<std::string>& extra_env, const fs::path& log) {
  pid_t pid = spawn(args, extra_env, log);
  if (pid < 0) return -1;
  return wait_exit(pid);
}

// One row per run: column -> text (NULL as "NULL"), keyed by run id.
using Rows = std::map<std::string, std::map<std::string, std::string>>;

// `quiet`: an unreadable catalog (not made yet) gives no rows instead of a test failure.
inline Rows query_runs(const fs::path& out, const std::vector<std::string>& columns,
                       bool quiet = false) {
  Rows rows;
  sqlite3* db = nullptr;
  const fs::path file = out / "catalog.sqlite";
  if (sqlite3_open_v2(file.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    sqlite3_close(db);
    if (!quiet) ADD_FAILURE() << "cannot open " << file;
    return rows;
  }
  sqlite3_busy_timeout(db, 10000);
  std::string sql = "SELECT id";
  for (const auto& c : columns) sql += ", " + c;
  sql += " FROM runs";
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr) != SQLITE_OK) {
    if (!quiet) ADD_FAILURE() << sqlite3_errmsg(db) << " in " << sql;
    sqlite3_close(db);
    return rows;
  }
  while (sqlite3_step(st) == SQLITE_ROW) {
    std::string id = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
    auto& row = rows[id];
    for (std::size_t i = 0; i < columns.size(); ++i) {
      const int c = static_cast<int>(i) + 1;
      if (sqlite3_column_type(st, c) == SQLITE_NULL) {
        row[columns[i]] = "NULL";
      } else if (sqlite3_column_type(st, c) == SQLITE_FLOAT) {
        std::ostringstream s;
        s.precision(17);
        s << sqlite3_column_double(st, c);
        row[columns[i]] = s.str();
      } else {
        row[columns[i]] = reinterpret_cast<const char*>(sqlite3_column_text(st, c));
      }
    }
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  return rows;
}

// The deterministic part of a catalog: everything but timings, hosts and workers.
inline const std::vector<std::string>& result_columns() {
  static const std::vector<std::string> cols = [] {
    std::vector<std::string> c = {"state", "seed", "theta", "protocol", "upstream", "config"};
    for (const auto& f : shields::result_schema())
      if (!f.column.empty() && f.deterministic) c.push_back(f.column);
    return c;
  }();
  return cols;
}

// A plan from text (errors name "plan.toml"), and the error its expansion throws ("" if none).
inline shields::sweep::Plan parse(const std::string& text) {
  return shields::sweep::parse_plan(text, "plan.toml");
}
inline std::string error_of(const std::string& text) {
  try {
    shields::sweep::expand_plan(parse(text));
  } catch (const shields::Error& e) {
    return e.what();
  }
  return "";
}

// Catalog rows with results, every run of the plan present.
inline Rows results(const fs::path& out) { return query_runs(out, result_columns()); }

inline void expect_same_results(const Rows& a, const Rows& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (const auto& [id, row] : a) {
    auto it = b.find(id);
    ASSERT_NE(it, b.end()) << what << ": no run " << id;
    for (const auto& [col, v] : row)
      EXPECT_EQ(v, it->second.at(col)) << what << ": " << id << "." << col;
  }
}

inline std::size_t count_state(const Rows& rows, const std::string& state) {
  std::size_t n = 0;
  for (const auto& [id, row] : rows) n += row.at("state") == state ? 1 : 0;
  return n;
}

inline std::vector<std::string> mpirun_prefix(int np, bool export_driver = false) {
  std::vector<std::string> args = {"mpirun", "--oversubscribe", "-np", std::to_string(np)};
  if (export_driver) args.insert(args.end(), {"-x", "SHIELDS_SWEEP_TEST_DRIVER"});
  return args;
}

// MPI tests need a build with MPI and an mpirun on PATH; the build without MPI skips them.
inline bool mpi_testable() {
  if (!shields::sweep::mpi_available()) return false;
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "");
  std::string d;
  while (std::getline(dirs, d, ':'))
    if (!d.empty() && ::access((fs::path(d) / "mpirun").c_str(), X_OK) == 0) return true;
  return false;
}

inline const std::vector<std::string>& mpi_env() {
  static const std::vector<std::string> env = {"OMPI_ALLOW_RUN_AS_ROOT=1",
                                               "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1",
                                               "OMPI_MCA_rmaps_base_oversubscribe=1"};
  return env;
}

}  // namespace sweep_test
