#pragma once
// A run interrupted and resumed through the CLI, against the same run whole (tests of layers
// that write checkpoints: tests/fluid).
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "support.hpp"
#include "shields/io/checkpoint.hpp"

namespace shields::test {

// Runs `cfg` whole, and interrupted at steps 4321 and 6500 and resumed (docs/formats.md): the
// checkpoint holds `section`, and the interrupted run writes the whole run's `files` byte for byte.
inline void expect_resumes_bit_for_bit(
    const std::filesystem::path& cfg, const std::string& name, const std::string& section,
    std::initializer_list<const char*> files = {"timeseries.csv", "profiles.csv",
                                                "final_state.csv"}) {
  const std::filesystem::path whole = fresh_dir(name + "_whole"), parts = fresh_dir(name + "_parts");
  ASSERT_EQ(shields_cli("run " + cfg.string() + " --quiet --out " + whole.string()), 0);
  ASSERT_EQ(
      shields_cli("run " + cfg.string() + " --quiet --stop-at-step 4321 --out " + parts.string()),
      3);
  EXPECT_TRUE(io::read_checkpoint(parts / "checkpoint.bin").has_section(section)) << section;
  ASSERT_EQ(shields_cli("run --quiet --resume " + parts.string() + " --stop-at-step 6500"), 3);
  ASSERT_EQ(shields_cli("run --quiet --resume " + parts.string()), 0);
  for (const char* f : files)
    EXPECT_EQ(read_text(whole / f), read_text(parts / f)) << f;
}

}  // namespace shields::test
