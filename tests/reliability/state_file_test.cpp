// io/state_file.cpp: start states the engine cannot run are refused, naming the grain and line;
// result writers refuse non-finite values.
#include <gtest/gtest.h>

#include <cmath>

#include <fmt/format.h>

#include "reliability.hpp"
#include "shields/io/state_file.hpp"

using namespace shields;
using shields::test::contains;

namespace {

const char* header = "# width = 10\nid,species,diameter,x,y,vx,vy\n";
// The large grain's diameter in a row: the model's size ratio.
const std::string large = fmt::format("{:.17g}", test::default_size_ratio());

// Rows 0..3 of a valid loose bed, then `extra`.
std::filesystem::path state_csv(const std::string& name, const std::string& extra) {
  const auto p = std::filesystem::temp_directory_path() /
                 ("shields_rel_state_" + name + "_" + std::to_string(::getpid()) + ".csv");
  test::write_text(p, std::string(header) +
                          "0,0,1,1.0,0.5,0,0\n1,0,1,3.0,0.5,0,0\n2,1," + large + ",5.0,0.7,0,0\n"
                          "3,0,1,7.0,0.5,0,0\n" + extra);
  return p;
}

std::string check(const std::filesystem::path& p) {
  return test::error_of([&] {
    io::LoadedState s = io::read_state_csv(p, test::default_size_ratio());
    io::check_start_state(s, test::default_size_ratio());
  });
}

}  // namespace

TEST(ReliabilityStateFile, ValidStateIsAccepted) { EXPECT_EQ(check(state_csv("ok", "")), ""); }

TEST(ReliabilityStateFile, GrainBelowTheWallIsRefusedWithItsLine) {
  const auto p = state_csv("below", "4,0,1,9.0,-1,0,0\n");
  const std::string err = check(p);
  EXPECT_TRUE(contains(err, p.string() + ":7: grain id 4")) << err;
  EXPECT_TRUE(contains(err, "below the bottom wall")) << err;
}

TEST(ReliabilityStateFile, XOutsideThePeriodIsRefused) {
  for (const char* x : {"-0.5", "10.5", "1e6"}) {
    const std::string err = check(state_csv("x", std::string("4,0,1,") + x + ",3,0,0\n"));
    EXPECT_TRUE(contains(err, ":7: grain id 4")) << err;
    EXPECT_TRUE(contains(err, "outside the periodic box [0, 10]")) << err;
  }
}

TEST(ReliabilityStateFile, CoincidentAndDeeplyOverlappingGrainsAreRefused) {
  std::string err = check(state_csv("same", "4,0,1,3.0,0.5,0,0\n"));
  EXPECT_TRUE(contains(err, "at the same position")) << err;
  EXPECT_TRUE(contains(err, ":4: grain id 1")) << err;
  EXPECT_TRUE(contains(err, ":7: grain id 4")) << err;
  // Overlapping by 0.9 D: centres 0.1 apart.
  err = check(state_csv("deep", "4,0,1,3.1,0.5,0,0\n"));
  EXPECT_TRUE(contains(err, "overlaps")) << err;
  EXPECT_TRUE(contains(err, "grain id 4")) << err;
  // Across the periodic boundary: x = 0.05 and x = 9.95 are 0.1 apart.
  err = check(state_csv("wrap", "4,0,1,9.95,5,0,0\n5,0,1,0.05,5,0,0\n"));
  EXPECT_TRUE(contains(err, "overlaps")) << err;
  // A shallow contact overlap (a settled bed) is fine.
  EXPECT_EQ(check(state_csv("shallow", "4,0,1,3.0,1.49,0,0\n")), "");
}

TEST(ReliabilityStateFile, DuplicateIdsAreRefused) {
  const std::string err = check(state_csv("dup", "2,0,1,9.0,3,0,0\n"));
  EXPECT_TRUE(contains(err, "duplicate id")) << err;
  EXPECT_TRUE(contains(err, ":7: grain id 2")) << err;
  EXPECT_TRUE(contains(err, ":5: grain id 2")) << err;
}

TEST(ReliabilityStateFile, BadImportExitsTwoAndWritesNothing) {
  const auto start = state_csv("cli", "4,0,1,9.0,-1,0,0\n");
  const auto cfg = test::write_config("import", test::small_config);
  const auto out = test::fresh_dir("import");
  std::string err;
  EXPECT_EQ(test::shields_cli("run " + cfg.string() + " --set run.start_from=" + start.string() +
                                  " --out " + out.string(), &err),
            2);
  EXPECT_TRUE(contains(err, "grain id 4")) << err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(ReliabilityStateFile, NonFiniteStateIsNeverWritten) {
  const Model m = test::model_with({"system.n=4", "system.width=10"});
  State s = test::make_state(10, {{{1, 0.5, 0, 0, 0}}, {{3, 0.5, NAN, 0, 0}}});
  const auto p = test::fresh_dir("nanstate");
  const std::string err = test::error_of([&] { io::write_state_csv(p, s, m, 0.0); });
  EXPECT_TRUE(contains(err, "would hold nan")) << err;
  EXPECT_FALSE(std::filesystem::exists(p));
}

TEST(ReliabilityStateFile, DuplicateHeaderColumnIsRefused) {
  // Found by fuzz_state_csv: a column named twice made a row read past its fields.
  const auto p = std::filesystem::temp_directory_path() /
                 ("shields_rel_state_dupcol_" + std::to_string(::getpid()) + ".csv");
  test::write_text(p, "id,x,y,diameter,x\n0,1,0.5,1\n");
  const std::string err = check(p);
  EXPECT_TRUE(contains(err, "header names column 'x' twice")) << err;
}

// Found by fuzz_state_csv: a width of 6.5e24 made the column count of the overlap search overflow
// (to INT64_MIN) and the search loop over 2^63 columns. Huge widths are searched with few, wide
// columns now: a loose state is accepted and an overlap is still found.
TEST(ReliabilityStateFile, HugeWidthIsSearchedInBoundedTime) {
  const auto p = std::filesystem::temp_directory_path() /
                 ("shields_rel_state_wide_" + std::to_string(::getpid()) + ".csv");
  const std::string rows = "0,0,1,1.0,0.5,0,0\n1,0,1,3.0,0.5,0,0\n2,1," + large + ",4e24,0.7,0,0\n";
  for (const char* width : {"6.491334027957012e+24", "1e300"}) {
    test::write_text(p, std::string("# width = ") + width + "\nid,species,diameter,x,y,vx,vy\n" + rows);
    EXPECT_EQ(check(p), "") << width;
    test::write_text(p, std::string("# width = ") + width + "\nid,species,diameter,x,y,vx,vy\n" +
                            rows + "3,0,1,3.1,0.5,0,0\n");
    EXPECT_TRUE(contains(check(p), "overlaps")) << width;
  }
  std::filesystem::remove(p);
}

TEST(ReliabilityStateFile, PresentButInvalidMetadataIsAnErrorNotIgnored) {
  const std::string rows = "id,species,diameter,x,y,vx,vy\n0,0,1,1.0,0.5,0,0\n1,0,1,3.0,0.5,0,0\n";
  for (const char* width : {"-20", "0", "8 junk", "nan"}) {
    const auto p = std::filesystem::temp_directory_path() /
                   ("shields_rel_state_meta_" + std::to_string(::getpid()) + ".csv");
    test::write_text(p, std::string("# width = ") + width + "\n" + rows);
    const std::string err = check(p);
    EXPECT_TRUE(contains(err, "width must be a finite number > 0")) << width << ": " << err;
    EXPECT_TRUE(contains(err, ":1:")) << err;
  }
}

TEST(ReliabilityStateFile, IdsMustBeExactIntegersInRange) {
  for (const char* id : {"1e30", "1.5", "-3", "x"}) {
    const std::string err = check(state_csv(std::string("id") + id, std::string(id) + ",0,1,9.0,0.5,0,0\n"));
    EXPECT_TRUE(contains(err, "column 'id': '" + std::string(id) + "' is not an integer from 0 to"))
        << id << ": " << err;
  }
}

TEST(ReliabilityStateFile, AByteOrderMarkIsSkipped) {
  const auto p = std::filesystem::temp_directory_path() /
                 ("shields_rel_state_bom_" + std::to_string(::getpid()) + ".csv");
  test::write_text(p, "\xEF\xBB\xBF# width = 10\nid,species,diameter,x,y,vx,vy\n"
                      "0,0,1,1.0,0.5,0,0\n1,0,1,3.0,0.5,0,0\n");
  EXPECT_EQ(check(p), "");
}
