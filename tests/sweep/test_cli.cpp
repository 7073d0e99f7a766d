// The commands as users type them: `shields plan`, `shields sweep` (locally and under mpirun with
// the real binary) and `shields catalog --csv`.
#include <set>

#include <gtest/gtest.h>

#include "helpers.hpp"
#include "shields/sweep/plan.hpp"

using namespace sweep_test;

namespace {

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream s(text);
  std::string line;
  while (std::getline(s, line)) out.push_back(line);
  return out;
}

// The CSV without the columns that differ between invocations (timings, hosts, workers, dates).
std::map<std::string, std::string> deterministic_csv(const std::string& csv) {
  auto lines = lines_of(csv);
  std::map<std::string, std::string> rows;
  if (lines.empty()) return rows;
  std::vector<std::string> header;
  {
    std::istringstream h(lines[0]);
    std::string col;
    while (std::getline(h, col, ',')) header.push_back(col);
  }
  const std::set<std::string> drop = {"wall_seconds", "particle_steps_per_second",
                                      "elapsed_seconds", "cpu_seconds", "started_at",
                                      "finished_at", "host",
                                      "worker", "plan_index", "point", "axes", "upstream_when"};
  for (std::size_t i = 1; i < lines.size(); ++i) {
    // Fields are plain here except the JSON `axes` (dropped): split on commas outside quotes.
    std::vector<std::string> fields;
    std::string f;
    bool quoted = false;
    for (char c : lines[i]) {
      if (c == '"') quoted = !quoted;
      if (c == ',' && !quoted) {
        fields.push_back(f);
        f.clear();
      } else {
        f += c;
      }
    }
    fields.push_back(f);
    std::string key, kept;
    for (std::size_t c = 0; c < header.size() && c < fields.size(); ++c) {
      if (header[c] == "id") key = fields[c];
      if (!drop.count(header[c])) kept += header[c] + "=" + fields[c] + ";";
    }
    rows[key] = kept;
  }
  return rows;
}

}  // namespace

TEST(SweepCli, PlanPrintsRunsAndRejectsTyposWithExit2) {
  TempDir dir("cli-plan");
  write_file(dir / "plan.toml", twelve_run_plan());
  ASSERT_EQ(run_command({shields_binary().string(), "plan", (dir / "plan.toml").string()}, {},
                        dir / "plan.out"),
            0);
  const std::string table = read_file(dir / "plan.out");
  const auto runs =
      shields::sweep::expand_plan(shields::sweep::load_plan(dir / "plan.toml"));
  for (const auto& r : runs) EXPECT_NE(table.find(r.id), std::string::npos) << r.id;
  // Notes on the plan's horizons (docs/protocols.md, Permanence: this plan's A runs get 40 τ_s,
  // its B holds 100 τ_s and an early verdict), title, header, runs, then the cost estimate: two
  // comment lines, a header, the plan's line and a closing comment.
  auto lines = lines_of(table);
  const std::string note = "plan " + (dir / "plan.toml").string() + ": note: ";
  ASSERT_GE(lines.size(), 2u);
  EXPECT_EQ(lines[0].rfind(note + "protocol B's permanence horizon (run.t_max = 100", 0), 0u) << table;
  EXPECT_EQ(lines[1].rfind(note + "6 protocol-B run(s) use the early verdict", 0), 0u) << table;
  lines.erase(lines.begin(), lines.begin() + 2);
  ASSERT_EQ(lines.size(), 2u + runs.size() + 5u) << table;
  EXPECT_EQ(lines[2 + runs.size()].rfind("# cost estimate", 0), 0u) << table;
  const std::string& plan_line = lines[2 + runs.size() + 3];
  EXPECT_EQ(plan_line.rfind((dir / "plan.toml").string() + " ", 0), 0u) << table;
  EXPECT_NE(plan_line.find(" 12 "), std::string::npos) << table;

  // --cost alone, for two plans: a line each and the total, at the given rates and core counts.
  ASSERT_EQ(run_command({shields_binary().string(), "plan", "--cost", (dir / "plan.toml").string(),
                         (dir / "plan.toml").string(), "--rates", "1e6,2e6", "--cores", "2,64"},
                        {}, dir / "cost.out"),
            0);
  const std::string cost = read_file(dir / "cost.out");
  EXPECT_EQ(lines_of(cost).size(), 7u + 2 * 2) << cost;  // and each plan's two notes
  EXPECT_NE(cost.find("given: --rates 1e6,2e6"), std::string::npos) << cost;
  EXPECT_NE(cost.find("wall on 64 cores (h)"), std::string::npos) << cost;
  EXPECT_NE(cost.find("\ntotal "), std::string::npos) << cost;
  for (const char* bad : {"1e6", "0,1e6"})
    EXPECT_EQ(run_command({shields_binary().string(), "plan", (dir / "plan.toml").string(),
                           "--rates", bad},
                          {}, dir / "bad-rates.out"),
              2)
        << bad;

  write_file(dir / "typo.toml", tiny_base() + "[[axis]]\nparam = \"model.gamma\"\nvalues = [1.0]\n"
                                              "[sweep]\nreplica = 3\n");
  EXPECT_EQ(run_command({shields_binary().string(), "plan", (dir / "typo.toml").string()}, {},
                        dir / "typo.out"),
            2);
  const std::string err = read_file(dir / "typo.out");
  EXPECT_NE(err.find("typo.toml:"), std::string::npos) << err;
  EXPECT_NE(err.find("replica"), std::string::npos) << err;
  EXPECT_EQ(run_command({shields_binary().string(), "sweep", (dir / "typo.toml").string(),
                         "--out", (dir / "out").string()},
                        {}, dir / "typo.out"),
            2);
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(SweepCli, SweepLocallyAndUnderMpirunGiveTheSameCsv) {
  TempDir dir("cli-sweep");
  write_file(dir / "plan.toml", twelve_run_plan());
  const std::string bin = shields_binary().string();
  ASSERT_EQ(run_command({bin, "sweep", (dir / "plan.toml").string(), "--out",
                         (dir / "local").string(), "--jobs", "2", "--progress-interval", "0"},
                        {}, dir / "local.log"),
            0)
      << read_file(dir / "local.log");
  const std::string log = read_file(dir / "local.log");
  EXPECT_NE(log.find("12/12 done"), std::string::npos) << log;  // progress lines
  EXPECT_NE(log.find("left ~"), std::string::npos) << log;

  ASSERT_EQ(run_command({bin, "catalog", (dir / "local").string(), "--csv"}, {},
                        dir / "local.csv"),
            0);
  const std::string csv = read_file(dir / "local.csv");
  EXPECT_EQ(lines_of(csv).size(), 13u) << csv;
  EXPECT_EQ(csv.rfind("id,", 0), 0u);
  ASSERT_EQ(run_command({bin, "catalog", (dir / "local").string()}, {}, dir / "summary.txt"), 0);
  EXPECT_NE(read_file(dir / "summary.txt").find("runs: 12"), std::string::npos);

  // The real binary under mpirun: rank 0 schedules, every rank runs.
  if (!mpi_testable()) GTEST_SKIP() << "built without MPI or no mpirun: the MPI part is skipped";
  auto args = mpirun_prefix(3);
  args.insert(args.end(), {bin, "sweep", (dir / "plan.toml").string(), "--out",
                           (dir / "mpi").string(), "--quiet"});
  ASSERT_EQ(run_command(args, mpi_env(), dir / "mpi.log"), 0) << read_file(dir / "mpi.log");
  ASSERT_EQ(run_command({bin, "catalog", (dir / "mpi").string(), "--csv"}, {}, dir / "mpi.csv"),
            0);
  const auto local_rows = deterministic_csv(csv);
  const auto mpi_rows = deterministic_csv(read_file(dir / "mpi.csv"));
  ASSERT_EQ(local_rows.size(), 12u);
  EXPECT_EQ(local_rows, mpi_rows);
  const Rows workers = query_runs(dir / "mpi", {"worker"});
  std::set<std::string> ranks;
  for (const auto& [id, row] : workers) ranks.insert(row.at("worker").substr(0, 5));
  EXPECT_GE(ranks.size(), 2u);
}

// A reproduction that could not draw its figures is refused before any sweep runs: a missing
// interpreter or figure script is exit 2 at the start, with nothing written under --out.
TEST(SweepCli, ReproduceRefusesAMissingFigureScriptOrPythonBeforeRunning) {
  TempDir dir("cli-reproduce-early");
  const std::string plans = std::string(SHIELDS_SOURCE_DIR) + "/examples/reproduce";
  const fs::path out = dir / "out";
  // `reproduce all --scale smoke` with `option value`: exit 2 and a message containing `says`.
  auto refused = [&](const std::string& option, const fs::path& value, const std::string& says) {
    const fs::path log = dir / (value.filename().string() + ".out");
    EXPECT_EQ(run_command({shields_binary().string(), "reproduce", "all", "--scale", "smoke",
                           "--out", out.string(), "--plans", plans, option, value.string()},
                          {}, log),
              2);
    EXPECT_NE(read_file(log).find(says), std::string::npos) << read_file(log);
  };
  refused("--python", dir / "no-python3", "no-python3 not found");
  refused("--figures-script", dir / "missing.py", "make_figures.py not found");
  EXPECT_FALSE(fs::exists(out / "sweeps"));
}

// `shields reproduce --dry-run`: the plans a reproduction needs, with their costs; nothing runs.
TEST(SweepCli, ReproduceDryRunPrintsEachPlansCostAndTheTotal) {
  TempDir dir("cli-dry-run");
  const std::string plans = std::string(SHIELDS_SOURCE_DIR) + "/examples/reproduce";
  ASSERT_EQ(run_command({shields_binary().string(), "reproduce", "all", "--scale", "medium",
                         "--dry-run", "--plans", plans, "--cores", "2"},
                        {}, dir / "medium.out"),
            0)
      << read_file(dir / "medium.out");
  const std::string out = read_file(dir / "medium.out");
  for (const char* p : {"medium/cessation ", "medium/stopping ", "medium/onset ", "medium/size ",
                        "\ntotal ", "wall on 2 cores (h)"})
    EXPECT_NE(out.find(p), std::string::npos) << p << "\n" << out;
  // The flow figure alone needs cessation and, where the scale has it, stopping.
  ASSERT_EQ(run_command({shields_binary().string(), "reproduce", "flow", "--scale", "small",
                         "--dry-run", "--plans", plans},
                        {}, dir / "small.out"),
            0);
  const std::string small = read_file(dir / "small.out");
  EXPECT_NE(small.find("small/cessation "), std::string::npos) << small;
  EXPECT_EQ(small.find("stopping"), std::string::npos) << small;
  EXPECT_EQ(small.find("\ntotal "), std::string::npos) << small;  // one plan: no total line
}
