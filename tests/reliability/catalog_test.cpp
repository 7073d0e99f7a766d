// sweep/catalog.cpp: a run is finished iff its summary.json exists, whatever the catalog says.
#include <gtest/gtest.h>

#include "reliability.hpp"

namespace fs = std::filesystem;
using shields::test::contains;

TEST(ReliabilityCatalog, RerunRunsWhoseSummaryOrDirectoryIsGone) {
  const auto plan = shields::test::write_config(
      "rerun_plan",
      "[system]\nn = 20\nwidth = 8.0\n[model]\nstiffness = 1000.0\n[run]\nt_max = 0.5\n"
      "[[axis]]\nparam = \"model.theta\"\nvalues = [0.1, 0.2, 0.3]\n");
  const fs::path out = shields::test::fresh_dir("rerun_sweep");
  const std::string sweep = "sweep " + plan.string() + " --out " + out.string() + " -j 2 --no-mpi";
  ASSERT_EQ(shields::test::shields_cli(sweep + " --quiet"), 0);
  std::vector<fs::path> runs;
  for (const auto& e : fs::directory_iterator(out / "runs")) runs.push_back(e.path());
  std::sort(runs.begin(), runs.end());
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
