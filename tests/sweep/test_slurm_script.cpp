// scripts/slurm/shields-sweep.sbatch outside Slurm: `mpirun -np 2` on a small plan shaped like the
// medium ones (an axis over (width, n) pairs, a settle step and protocol B from the settled bed),
// stopped by SIGTERM to the script as Slurm's `--signal=B:TERM` sends it, then run again: the
// second job finishes every run, and no run finished by the first one runs again.
#include <chrono>
#include <csignal>
#include <thread>

#include <gtest/gtest.h>

#include "helpers.hpp"

using namespace sweep_test;

namespace {

std::string medium_like_plan() {
  return tiny_base("checkpoint_interval = 0.02") + R"(
[sweep]
name = "medium-like"
replicas = 2
seed = 3

[[axis]]
params = ["system.width", "system.n"]
values = [[8.0, 20], [10.0, 24]]

[[chain]]
name = "settle"
run = { protocol = "A", t_max = 40.0 }

[[chain]]
name = "onset"
from = "settle"
when = ["stopped"]
run = { protocol = "B", ramp_fraction = 0.2, t_hold_max = 5.0, theta_max = 1.0, t_max = 100.0 }
)";
}

}  // namespace

TEST(SlurmScript, MpirunStoppedByTermAndResubmittedFinishesEveryRunOnce) {
  if (!mpi_testable()) GTEST_SKIP() << "built without MPI or no mpirun: skipped";
  TempDir dir("slurm");
  write_file(dir / "plan.toml", medium_like_plan());
  const fs::path out = dir / "out";
  const std::string script = std::string(SHIELDS_SOURCE_DIR) + "/scripts/slurm/shields-sweep.sbatch";
  std::vector<std::string> env = mpi_env();
  env.insert(env.end(), {"SHIELDS=" + shields_binary().string(),
                         "SHIELDS_LAUNCH=mpirun --oversubscribe -np 2", "SLURM_JOB_ID="});
  const std::vector<std::string> args = {"bash", script, (dir / "plan.toml").string(),
                                         out.string(), "--quiet"};

  // The first job: SIGTERM to the batch shell once some runs are done.
  const pid_t pid = spawn(args, env, dir / "job1.log");
  ASSERT_GT(pid, 0);
  std::size_t done_at_term = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, WNOHANG), 0) << "the job ended early:\n"
                                                  << read_file(dir / "job1.log");
    if (!fs::exists(out / "catalog.sqlite")) continue;
    done_at_term = count_state(query_runs(out, {"state"}, true), "done");
    if (done_at_term >= 2) break;
  }
  ASSERT_GE(done_at_term, 2u) << read_file(dir / "job1.log");
  ::kill(pid, SIGTERM);
  const int first = wait_exit(pid);
  const Rows stopped = query_runs(out, {"state", "finished_at", "summary", "attempts"});
  ASSERT_EQ(stopped.size(), 8u);
  const std::size_t finished = count_state(stopped, "done") + count_state(stopped, "skipped");
  if (finished == 8u) GTEST_SKIP() << "the sweep ended before the signal reached it";
  EXPECT_EQ(first, 3) << read_file(dir / "job1.log");
  EXPECT_FALSE(fs::exists(out / "slurm-resubmits")) << "resubmitted outside Slurm";

  // The resubmitted job: the same command finishes the rest.
  ASSERT_EQ(run_command(args, env, dir / "job2.log"), 0) << read_file(dir / "job2.log");
  const Rows after = query_runs(out, {"state", "finished_at", "summary", "attempts"});
  ASSERT_EQ(after.size(), 8u);
  for (const auto& [id, row] : after) {
    EXPECT_TRUE(row.at("state") == "done" || row.at("state") == "skipped") << id << row.at("state");
    const auto& before = stopped.at(id);
    if (before.at("state") != "done") continue;
    EXPECT_EQ(row.at("finished_at"), before.at("finished_at")) << id << " ran again";
    EXPECT_EQ(row.at("summary"), before.at("summary")) << id;
    EXPECT_EQ(row.at("attempts"), "1") << id;
  }
  // Every run that ran records its actual cost: CPU seconds of its processes, at most its wall
  // time (one thread per run) plus the clock's granularity.
  for (const auto& [id, row] : query_runs(out, {"state", "cpu_seconds", "elapsed_seconds"})) {
    if (row.at("state") != "done") continue;
    EXPECT_GT(std::stod(row.at("cpu_seconds")), 0.0) << id;
    EXPECT_LE(std::stod(row.at("cpu_seconds")), std::stod(row.at("elapsed_seconds")) + 0.05) << id;
  }
  // The same numbers as one uninterrupted local sweep.
  ASSERT_EQ(run_sweep(options(dir / "plan.toml", dir / "ref", 2)), shields::sweep::kSweepComplete);
  expect_same_results(results(dir / "ref"), results(out), "stopped by TERM and resumed");
}
