// End-to-end sweeps with the real `shields run` (SHIELDS_BINARY): same numbers with 1 job, 2 jobs
// and 3 MPI ranks; SIGKILL and resume; a failing point; refused and accepted plan changes.
#include <fcntl.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "helpers.hpp"
#include "shields/base/error.hpp"
#include "shields/sweep/sweep.hpp"

using namespace shields;
using namespace shields::sweep;
using namespace sweep_test;


TEST(SweepRun, TwelveRunsGiveTheSameCatalogWithOneTwoJobsAndThreeMpiRanks) {
  TempDir dir("same");
  write_file(dir / "plan.toml", twelve_run_plan());
  EXPECT_EQ(run_sweep(options(dir / "plan.toml", dir / "j1", 1)), kSweepComplete);
  EXPECT_EQ(run_sweep(options(dir / "plan.toml", dir / "j2", 2)), kSweepComplete);
  const Rows one = results(dir / "j1");
  ASSERT_EQ(one.size(), 12u);
  // The runs really ran: every A run finished, and every B run that could start finished.
  std::size_t done = count_state(one, "done");
  EXPECT_GE(done, 8u);
  EXPECT_EQ(done + count_state(one, "skipped"), 12u);
  for (const auto& [id, row] : one)
    if (row.at("state") == "done") {
      EXPECT_NE(row.at("steps"), "NULL") << id;
    }
  expect_same_results(one, results(dir / "j2"), "2 jobs");

  // Three MPI ranks: test_sweep itself is the driver (see driver.cpp).
  if (!mpi_testable()) GTEST_SKIP() << "built without MPI or no mpirun: the MPI part is skipped";
  const int rc = run_command(
      [&] {
        auto args = mpirun_prefix(3, true);
        args.push_back(self_binary().string());
        return args;
      }(),
      [&] {
        auto env = mpi_env();
        env.push_back("SHIELDS_SWEEP_TEST_DRIVER=" +
                      driver_spec(dir / "plan.toml", dir / "mpi", 1, "auto"));
        return env;
      }(),
      dir / "mpi.log");
  ASSERT_EQ(rc, kSweepComplete) << read_file(dir / "mpi.log");
  const Rows mpi = results(dir / "mpi");
  expect_same_results(one, mpi, "mpirun -np 3");
  // The work really was spread: more than one rank ran runs.
  auto workers = query_runs(dir / "mpi", {"worker"});
  std::set<std::string> ranks;
  for (const auto& [id, row] : workers) ranks.insert(row.at("worker").substr(0, 5));
  EXPECT_GE(ranks.size(), 2u) << read_file(dir / "mpi.log");
  for (const auto& [id, row] : query_runs(dir / "mpi", {"host", "version"})) {
    EXPECT_NE(row.at("host"), "NULL") << id;
    EXPECT_NE(row.at("version"), "NULL") << id;
  }
}

TEST(SweepRun, KilledSweepResumesAndEveryRunFinishesOnce) {
  TempDir dir("kill");
  // Checkpoints every 20 ms of wall time, so that runs in flight at the kill usually have one.
  write_file(dir / "plan.toml", twelve_run_plan("[0.02, 0.05, 0.1]", "checkpoint_interval = 0.02"));
  // Reference: an uninterrupted sweep.
  ASSERT_EQ(run_sweep(options(dir / "plan.toml", dir / "ref", 2)), kSweepComplete);
  const Rows reference = results(dir / "ref");

  // A sweep in its own process, SIGKILLed (with its whole process group) mid-way.
  const fs::path out = dir / "out";
  const pid_t pid = spawn({self_binary().string()},
                          {"SHIELDS_SWEEP_TEST_DRIVER=" + driver_spec(dir / "plan.toml", out, 1, "off")},
                          dir / "driver.log");
  ASSERT_GT(pid, 0);
  std::size_t done_at_kill = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, WNOHANG), 0) << "the sweep ended early:\n"
                                                  << read_file(dir / "driver.log");
    if (!fs::exists(out / "catalog.sqlite")) continue;
    done_at_kill = count_state(query_runs(out, {"state"}, true), "done");
    if (done_at_kill >= 3) break;
  }
  ::kill(-pid, SIGKILL);
  EXPECT_EQ(wait_exit(pid), 128 + SIGKILL);
  const Rows killed = query_runs(out, {"state", "finished_at", "summary", "attempts"});
  ASSERT_EQ(killed.size(), 12u);
  const std::size_t finished_before = count_state(killed, "done") + count_state(killed, "skipped");
  ASSERT_GE(finished_before, 3u);
  ASSERT_LT(finished_before, 12u) << "the sweep ended before it was killed: nothing to test";

  // The same command again: only the unfinished runs run, each once.
  ASSERT_EQ(run_sweep(options(dir / "plan.toml", out, 2)), kSweepComplete);
  const Rows after = query_runs(out, {"state", "finished_at", "summary", "attempts"});
  ASSERT_EQ(after.size(), 12u);
  for (const auto& [id, row] : killed) {
    if (row.at("state") != "done") continue;
    EXPECT_EQ(after.at(id).at("finished_at"), row.at("finished_at")) << id << " ran again";
    EXPECT_EQ(after.at(id).at("summary"), row.at("summary")) << id;
    EXPECT_EQ(after.at(id).at("attempts"), "1") << id;
  }
  for (const auto& [id, row] : after) {
    EXPECT_NE(row.at("state"), "pending") << id;
    EXPECT_NE(row.at("state"), "running") << id;
    // What the catalog holds is what the run directory holds.
    if (row.at("state") == "done") {
      EXPECT_EQ(row.at("summary"), read_file(out / "runs" / id / "summary.json")) << id;
    }
  }
  expect_same_results(reference, results(out), "killed and resumed");
  // A third invocation has nothing to do.
  ASSERT_EQ(run_sweep(options(dir / "plan.toml", out, 2)), kSweepComplete);
  expect_same_results(reference, results(out), "third invocation");
  Rows expected;
  for (const auto& [id, row] : after)
    expected[id] = {{"finished_at", row.at("finished_at")}, {"attempts", row.at("attempts")}};
  EXPECT_EQ(query_runs(out, {"finished_at", "attempts"}), expected);
}

TEST(SweepRun, FailingPointIsRecordedAndTheOthersFinish) {
  TempDir dir("bad");
  // theta = 1e7 passes the plan's validation; its run refuses it (a flow the time step cannot
  // resolve: README "Failure behaviour"), a failure recorded like any other.
  write_file(dir / "plan.toml", twelve_run_plan("[0.02, 1.0e7, 0.05]"));
  ASSERT_EQ(run_sweep(options(dir / "plan.toml", dir / "out", 2)), kSweepSomeFailed);
  const Rows rows = query_runs(dir / "out", {"state", "theta", "step", "error", "exit_code",
                                             "status"});
  ASSERT_EQ(rows.size(), 12u);
  std::size_t failed = 0, skipped = 0, done = 0;
  for (const auto& [id, row] : rows) {
    const bool bad = std::stod(row.at("theta")) > 1e6;
    if (bad && row.at("step") == "A") {
      EXPECT_EQ(row.at("state"), "failed") << id;
      EXPECT_EQ(row.at("exit_code"), "2") << id;
      EXPECT_NE(row.at("error").find("the step cannot resolve"), std::string::npos)
          << row.at("error");
      ++failed;
    } else if (bad) {
      EXPECT_EQ(row.at("state"), "skipped") << id;
      EXPECT_NE(row.at("error").find("failed"), std::string::npos) << row.at("error");
      ++skipped;
    } else {
      EXPECT_NE(row.at("state"), "failed") << id << ": " << row.at("error");
      done += row.at("state") == "done";
    }
  }
  EXPECT_EQ(failed, 2u);
  EXPECT_EQ(skipped, 2u);
  EXPECT_GE(done, 6u);
  // Run again: failed runs stay failed (not retried) unless asked.
  ASSERT_EQ(run_sweep(options(dir / "plan.toml", dir / "out", 2)), kSweepSomeFailed);
  auto attempts = query_runs(dir / "out", {"attempts", "state"});
  for (const auto& [id, row] : attempts)
    if (row.at("state") == "failed") {
      EXPECT_EQ(row.at("attempts"), "1") << id;
    }
  auto retry = options(dir / "plan.toml", dir / "out", 2);
  retry.retry_failed = true;
  ASSERT_EQ(run_sweep(retry), kSweepSomeFailed);
  attempts = query_runs(dir / "out", {"attempts", "state"});
  for (const auto& [id, row] : attempts)
    if (row.at("state") == "failed") {
      EXPECT_EQ(row.at("attempts"), "2") << id;
    }
}

TEST(SweepRun, BadPlanWritesNothingChangedPlanIsRefusedAddedPointsRun) {
  TempDir dir("change");
  // A typo: an error naming the file, line and key; no directory made.
  write_file(dir / "typo.toml", tiny_base() + "\n[[axis]]\nparam = \"model.gama\"\n"
                                                        "values = [1.0, 2.0]\n");
  try {
    run_sweep(options(dir / "typo.toml", dir / "out", 1));
    ADD_FAILURE() << "a typo must be an error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("typo.toml:"), std::string::npos) << msg;
    EXPECT_NE(msg.find("model.gama"), std::string::npos) << msg;
  }
  EXPECT_FALSE(fs::exists(dir / "out"));

  // Two thetas, A only.
  auto plan = [&](const std::string& thetas, const std::string& gamma) {
    return tiny_base() + "[sweep]\nseed = 3\n[[axis]]\nparam = \"model.theta\"\n"
                                    "values = " + thetas + "\n[[axis]]\nparam = \"model.gamma\"\n"
                                    "values = [" + gamma + "]\n";
  };
  write_file(dir / "p.toml", plan("[0.02, 0.05]", "2.0"));
  ASSERT_EQ(run_sweep(options(dir / "p.toml", dir / "out", 2)), kSweepComplete);
  const Rows first = query_runs(dir / "out", {"finished_at", "summary"});
  ASSERT_EQ(first.size(), 2u);

  // Changing a value of an existing point is refused, and nothing changes.
  write_file(dir / "p.toml", plan("[0.02, 0.06]", "2.0"));
  EXPECT_THROW(run_sweep(options(dir / "p.toml", dir / "out", 2)), Error);
  EXPECT_EQ(query_runs(dir / "out", {"finished_at", "summary"}), first);

  // Adding points runs only the new ones.
  write_file(dir / "p.toml", plan("[0.01, 0.02, 0.05]", "2.0, 1.5"));
  ASSERT_EQ(run_sweep(options(dir / "p.toml", dir / "out", 2)), kSweepComplete);
  const Rows grown = query_runs(dir / "out", {"finished_at", "summary", "state"});
  ASSERT_EQ(grown.size(), 6u);
  for (const auto& [id, row] : first) {
    EXPECT_EQ(grown.at(id).at("finished_at"), row.at("finished_at")) << id;
    EXPECT_EQ(grown.at(id).at("summary"), row.at("summary")) << id;
  }
  EXPECT_EQ(count_state(grown, "done"), 6u);

  // A second sweep on a directory in use is refused (the lock), and a non-empty non-sweep
  // directory too.
  {
    // Another process holds the lock, as a running sweep would.
    int ready[2];
    ASSERT_EQ(::pipe(ready), 0);
    const pid_t holder = ::fork();
    ASSERT_GE(holder, 0);
    if (holder == 0) {
      const int fd = ::open((dir / "out" / ".sweep.lock").c_str(), O_RDWR);
      struct flock fl {};
      fl.l_type = F_WRLCK;
      fl.l_whence = SEEK_SET;
      const char ok = (fd >= 0 && ::fcntl(fd, F_SETLK, &fl) == 0) ? 'y' : 'n';
      if (::write(ready[1], &ok, 1) != 1) std::_Exit(1);
      ::pause();
      std::_Exit(0);
    }
    char ok = 0;
    ASSERT_EQ(::read(ready[0], &ok, 1), 1);
    EXPECT_EQ(ok, 'y');
    try {
      run_sweep(options(dir / "p.toml", dir / "out", 1));
      ADD_FAILURE() << "a locked directory must be refused";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("another sweep"), std::string::npos) << e.what();
    }
    ::kill(holder, SIGKILL);
    wait_exit(holder);
    ::close(ready[0]);
    ::close(ready[1]);
  }
  fs::create_directories(dir / "other");
  write_file(dir / "other" / "x.txt", "x");
  EXPECT_THROW(run_sweep(options(dir / "p.toml", dir / "other", 1)), Error);
}

// A run that was in flight when its sweep died, with a checkpoint on disk: the next sweep resumes
// it from the checkpoint (not from scratch) and gets the numbers of an uninterrupted run. A run
// that finished just before the sweep died (summary.json written, catalog still "running") is
// taken as it is, without running again.
TEST(SweepRun, UnfinishedRunResumesFromItsCheckpointWithTheSameNumbers) {
  TempDir dir("resume");
  write_file(dir / "plan.toml", tiny_base() + "[sweep]\nseed = 5\n[[axis]]\nparam = \"model.theta\"\n"
                                              "values = [0.02, 0.05, 0.1]\n");
  ASSERT_EQ(run_sweep(options(dir / "plan.toml", dir / "ref", 2)), kSweepComplete);
  const fs::path out = dir / "out";
  ASSERT_EQ(run_sweep(options(dir / "plan.toml", out, 2)), kSweepComplete);
  const Rows before = query_runs(out, {"finished_at", "attempts"});
  ASSERT_EQ(before.size(), 3u);
  const std::string resumed_id = before.begin()->first;
  const std::string ingested_id = std::next(before.begin())->first;
  const fs::path run_dir = out / "runs" / resumed_id;

  // Put resumed_id back in the middle of its run: a checkpoint at step 3000, no summary. The run
  // is started as the sweep starts its runs (SHIELDS_SWEEP_RUN: run --force into a sweep's run
  // directory is refused otherwise).
  ASSERT_EQ(run_command({shields_binary().string(), "run", (run_dir / "sweep-config.toml").string(),
                         "--out", run_dir.string(), "--quiet", "--force", "--stop-at-step", "3000"},
                        {"SHIELDS_SWEEP_RUN=1"}, dir / "stop.log"),
            3)
      << read_file(dir / "stop.log");
  ASSERT_TRUE(fs::exists(run_dir / "checkpoint.bin"));
  ASSERT_FALSE(fs::exists(run_dir / "summary.json"));
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open((out / "catalog.sqlite").c_str(), &db), SQLITE_OK);
    const std::string sql = "UPDATE runs SET state='running' WHERE id IN ('" + resumed_id +
                            "', '" + ingested_id + "')";
    ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
  }
  ASSERT_EQ(run_sweep(options(dir / "plan.toml", out, 2)), kSweepComplete);
  expect_same_results(results(dir / "ref"), results(out), "resumed");
  const Rows after = query_runs(out, {"finished_at", "attempts", "resumes", "state"});
  EXPECT_EQ(after.at(resumed_id).at("resumes"), "1");
  EXPECT_NE(read_file(run_dir / "stderr.log").find("resume on"), std::string::npos);
  EXPECT_FALSE(fs::exists(run_dir / "checkpoint.bin"));
  EXPECT_EQ(after.at(ingested_id).at("resumes"), "0");
  EXPECT_EQ(after.at(ingested_id).at("state"), "done");
  // Not started again: its log holds one start only.
  const std::string log = read_file(out / "runs" / ingested_id / "stderr.log");
  EXPECT_EQ(log.find("== sweep"), log.rfind("== sweep")) << log;
}

// Protocol B from beds that came to rest under flow (docs/protocols.md, "Starting beds"): step A
// brings a random placement to rest at Θ_A = 0.05; B ramps from its final state at Θ_A (no
// run.theta_start), B_given from the same bed at a given Θ. The first row of each B run's
// timeseries holds its start Θ.
TEST(SweepRun, ProtocolBRampsFromBedsStoppedUnderFlowAtThetaAOrAGivenTheta) {
  TempDir dir("stopped_beds");
  write_file(dir / "plan.toml", tiny_base() + R"(
[sweep]
name = "stopped_beds"
replicas = 2
seed = 9

[[axis]]
param = "model.theta"
values = [0.05]

[[chain]]
name = "A"
run = { protocol = "A" }

[[chain]]
name = "B"
from = "A"
when = ["stopped"]
run = { protocol = "B", ramp_fraction = 0.2, theta_max = 0.3, t_max = 20.0 }

[[chain]]
name = "B_given"
from = "A"
when = ["stopped"]
run = { protocol = "B", theta_start = 0.1, ramp_fraction = 0.2, theta_max = 0.3, t_max = 20.0 }
)");
  ASSERT_EQ(run_sweep(options(dir / "plan.toml", dir / "out", 2)), kSweepComplete);
  const Rows rows = query_runs(dir / "out", {"step", "state", "status"});
  int b_runs = 0;
  for (const auto& [id, row] : rows) {
    if (row.at("step") == "A") {
      ASSERT_EQ(row.at("status"), "stopped") << id;  // the beds these B runs start from
      continue;
    }
    ASSERT_EQ(row.at("state"), "done") << id;
    std::ifstream ts(dir / "out" / "runs" / id / "timeseries.csv");
    std::string header, first;
    std::getline(ts, header);
    while (!header.empty() && header[0] == '#') std::getline(ts, header);
    std::getline(ts, first);
    std::vector<std::string> names, values;
    for (std::stringstream h(header), f(first); ;) {
      std::string a, b;
      if (!std::getline(h, a, ',') || !std::getline(f, b, ',')) break;
      names.push_back(a), values.push_back(b);
    }
    const auto at = std::find(names.begin(), names.end(), "theta");
    ASSERT_NE(at, names.end()) << header;
    const double theta0 = std::stod(values[at - names.begin()]);
    EXPECT_DOUBLE_EQ(theta0, row.at("step") == "B" ? 0.05 : 0.1) << id;
    ++b_runs;
  }
  EXPECT_EQ(b_runs, 4);
}
