// The golden cases cover the registries (tests/golden/coverage.hpp): every registered law and
// every choice of the physics sections has a forces case and a run case, every case has its file
// and every file its case.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>

#include "coverage.hpp"

using namespace shields;

namespace {

const std::filesystem::path data_dir = std::filesystem::path(SHIELDS_SOURCE_DIR) / "tests/golden/data";

std::string joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& l : lines) out += "\n  " + l;
  return out;
}

TEST(GoldenCoverage, EveryRegisteredLawAndModelChoiceHasAForcesAndARunCase) {
  const std::vector<std::string> missing = golden::uncovered(golden::cases());
  EXPECT_TRUE(missing.empty()) << "add golden cases (tests/golden/golden.hpp, then "
                                  "build/bin/make_golden tests/golden/data --missing) for:"
                               << joined(missing);
}

// The registries' entries are all there: the list is derived from them, not written out.
TEST(GoldenCoverage, TheListHoldsEveryRegistry) {
  const std::set<std::string> r = golden::registered();
  for (const auto& name : kernels::FluidProfiles::names())
    EXPECT_TRUE(r.count("model.fluid_profile = " + name)) << name;
  for (const auto& name : kernels::DragLaws::names())
    EXPECT_TRUE(r.count("model.drag_law = " + name)) << name;
  EXPECT_TRUE(r.count("pair law " + std::string(kernels::LinearCohesion::name)));
  EXPECT_TRUE(r.count("tangential law"));
  EXPECT_TRUE(r.count("model.wall_friction = coulomb"));
}

// The check can fail: the list without a law's cases names that law, and only it.
TEST(GoldenCoverage, ACaseRemovedIsSeen) {
  std::vector<golden::Case> c = golden::cases();
  std::erase_if(c, [](const golden::Case& k) {
    return k.name.find("dallavalle") != std::string::npos;
  });
  EXPECT_EQ(golden::uncovered(c),
            (std::vector<std::string>{"model.drag_law = dallavalle: no forces case",
                                      "model.drag_law = dallavalle: no run case"}));
  c = golden::cases();
  std::erase_if(c, [](const golden::Case& k) { return k.name == "run_bed_cohesion_1tau"; });
  EXPECT_EQ(golden::uncovered(c), std::vector<std::string>{"pair law cohesion: no run case"});
}

TEST(GoldenCoverage, EveryCaseHasItsFileAndEveryFileItsCase) {
  std::set<std::string> files, names;
  for (const auto& e : std::filesystem::directory_iterator(data_dir))
    if (e.path().extension() == ".txt" && e.path().stem() != "dense_bed")
      files.insert(e.path().stem().string());
  for (const auto& c : golden::cases()) EXPECT_TRUE(names.insert(c.name).second) << c.name;
  EXPECT_EQ(files, names);
}

}  // namespace
