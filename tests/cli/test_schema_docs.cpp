// The result schema drives the docs: the tables of docs/formats.md and docs/sweep.md are the output
// of `shields schema --markdown summary|catalog`, and summary.json holds exactly its fields.
#include <gtest/gtest.h>

#include <cstdlib>
#include <set>

#include <nlohmann/json.hpp>

#include "../support/support.hpp"
#include "shields/cli/commands.hpp"
#include "shields/model/result_schema.hpp"

namespace fs = std::filesystem;

namespace {

// The text between "<!-- shields schema --markdown WHICH -->" and "<!-- end -->" in a doc.
std::string generated_block(const std::string& doc, const std::string& which) {
  const std::string begin = "<!-- shields schema --markdown " + which + " -->\n";
  const auto a = doc.find(begin);
  if (a == std::string::npos) return "(no block '" + begin + "')";
  const auto b = doc.find("<!-- end -->", a);
  return doc.substr(a + begin.size(), b - a - begin.size());
}

// Every path of a JSON object's leaves ('.'-separated; arrays count as leaves).
void leaves(const nlohmann::json& j, const std::string& prefix, std::set<std::string>& out) {
  for (const auto& [k, v] : j.items()) {
    const std::string path = prefix.empty() ? k : prefix + "." + k;
    if (v.is_object()) leaves(v, path, out);
    else out.insert(path);
  }
}

// A tiny run's configuration, written next to its output directory (`model`: its [model] lines).
fs::path tiny_config(const fs::path& out, const std::string& model = "") {
  const fs::path cfg = out.string() + ".toml";
  shields::test::write_text(cfg, "[system]\nn = 20\nwidth = 8.0\n[model]\n" + model +
                                     "[run]\nt_max = 0.5\n");
  return cfg;
}

}  // namespace

TEST(SchemaDocs, FormatsAndSweepDocsHoldTheGeneratedTables) {
  const fs::path docs = fs::path(SHIELDS_SOURCE_DIR) / "docs";
  EXPECT_EQ(generated_block(shields::test::read_text(docs / "formats.md"), "summary"),
            shields::cli::schema_markdown("summary"))
      << "regenerate with: build/bin/shields schema --markdown summary";
  EXPECT_EQ(generated_block(shields::test::read_text(docs / "formats.md"), "timeseries"),
            shields::cli::schema_markdown("timeseries"))
      << "regenerate with: build/bin/shields schema --markdown timeseries";
  EXPECT_EQ(generated_block(shields::test::read_text(docs / "sweep.md"), "catalog"),
            shields::cli::schema_markdown("catalog"))
      << "regenerate with: build/bin/shields schema --markdown catalog";
}

TEST(SchemaDocs, SummaryJsonHoldsExactlyTheSchemaFields) {
  const fs::path out = shields::test::fresh_dir("schema_summary");
  ASSERT_EQ(shields::test::shields_cli("run " + tiny_config(out).string() + " --quiet --out " +
                                       out.string()),
            0);
  const auto j = nlohmann::json::parse(shields::test::read_text(out / "summary.json"));
  std::set<std::string> got, declared;
  leaves(j, "", got);
  for (const auto& f : shields::result_schema())
    if (!f.optional) declared.insert(f.path);  // those of Python's log and updaters only
  EXPECT_EQ(got, declared);
  EXPECT_EQ(j["lens"], "table");
}

TEST(SchemaDocs, TheExactLensIsRecordedInTheSummary) {
  const fs::path out = shields::test::fresh_dir("schema_lens");
  const int rc = shields::test::shields_cli("run " + tiny_config(out, "lens = \"exact\"\n").string() +
                                            " --quiet --out " + out.string());
  ASSERT_EQ(rc, 0);
  const auto j = nlohmann::json::parse(shields::test::read_text(out / "summary.json"));
  EXPECT_EQ(j["lens"], "exact");
}
