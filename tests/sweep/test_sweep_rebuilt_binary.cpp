// A sweep started from the shields binary keeps starting its runs from that image when the file
// is replaced mid-way (a rebuild during a long sweep): its runs start /proc/self/exe, not the path.
#include <sys/stat.h>

#include <gtest/gtest.h>

#include "helpers.hpp"

using namespace sweep_test;

TEST(SweepRun, ABinaryReplacedMidSweepChangesNoneOfItsRuns) {
  TempDir dir("rebuilt");
  write_file(dir / "plan.toml", twelve_run_plan());
  const fs::path copy = dir / "shields-copy";
  fs::copy_file(shields_binary(), copy);
  fs::permissions(copy, fs::perms::owner_all);
  const fs::path out = dir / "out";
  const pid_t pid = spawn({copy.string(), "sweep", (dir / "plan.toml").string(), "--out",
                           out.string(), "--jobs", "1"},
                          {}, dir / "sweep.log");
  ASSERT_GT(pid, 0);
  // Once the sweep runs, the file is replaced as a rebuild replaces it: removed, then a new file
  // (here one that cannot run) at the same path.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!fs::exists(out / "catalog.sqlite") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  fs::remove(copy);
  write_file(copy, "not a program\n");
  const int rc = wait_exit(pid);
  ASSERT_EQ(rc, 0) << read_file(dir / "sweep.log");
  const Rows rows = results(out);
  ASSERT_EQ(rows.size(), 12u);
  EXPECT_EQ(count_state(rows, "done") + count_state(rows, "skipped"), 12u)
      << read_file(dir / "sweep.log");
}
