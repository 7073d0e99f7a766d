// model/params.cpp and model/param_rows.cpp: the parameter table, TOML and --set parsing,
// validation against the ranges, the canonical value text, and the "did you mean" of unknown
// names (model/spelling.hpp).
#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <functional>
#include <limits>
#include <set>

#include "shields/kernels/drag.hpp"
#include "shields/kernels/fluid.hpp"
#include "shields/base/error.hpp"
#include "shields/model/params.hpp"
#include "shields/model/protocol_table.hpp"
#include "shields/model/result_schema.hpp"
#include "shields/model/spelling.hpp"

using namespace shields;

namespace {

// The message of the shields::Error that f throws ("" if none).
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

const ParamSpec& spec(const char* name) {
  const ParamSpec* p = find_param(name);
  if (!p) throw std::logic_error(std::string("no parameter ") + name);
  return *p;
}

}  // namespace

TEST(ParamTable, NamesAreUniqueSectionsContiguousAndEveryDefaultInItsOwnRange) {
  std::set<std::string> names, closed_sections;
  std::string section;
  for (const auto& p : parameter_table()) {
    EXPECT_TRUE(names.insert(p.name()).second) << p.name();
    if (p.section != section) {
      EXPECT_TRUE(closed_sections.insert(section).second) << "section " << p.section << " split";
      section = p.section;
    }
    EXPECT_NO_THROW(validate_value(p, p.default_value, "default")) << p.name();
    EXPECT_FALSE(p.doc.empty()) << p.name();
    EXPECT_FALSE(p.reference.empty()) << p.name();
    EXPECT_EQ(find_param(p.name()), &p);
  }
  EXPECT_EQ(find_param("system.nonsense"), nullptr);
}

namespace {
// The row `name` offers exactly the laws of Laws, and its doc, after `what`, names each with the
// law's own doc: a law added to the registry is documented with no edit to the rows.
template <class Laws>
void expect_choices_from_the_laws(const char* name, const std::string& what) {
  const ParamSpec& p = spec(name);
  EXPECT_EQ(p.doc.rfind(what, 0), 0u) << p.doc;
  const auto names = Laws::names();
  const auto docs = Laws::docs();
  EXPECT_EQ(p.choices, names) << name;
  ASSERT_EQ(docs.size(), names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_FALSE(docs[i].empty()) << names[i];
    EXPECT_TRUE(contains(p.doc, names[i] + ": " + docs[i])) << name << ": " << p.doc;
  }
}
}  // namespace

TEST(ParamTable, LawChoicesAreDocumentedByTheLawsRows) {
  expect_choices_from_the_laws<kernels::FluidProfiles>("model.fluid_profile",
                                                       "fluid velocity profile: ");
  expect_choices_from_the_laws<kernels::DragLaws>("model.drag_law", "drag law: ");
}

TEST(ParamTable, AProtocolsRowDeclaresItsOwnParameters) {
  // Protocol B's ramp and holds and the schedule's table are rows of their protocols' rows of
  // model/protocol_table.hpp: the table holds each of them once, in the [run] section, in the
  // protocols' order at its end, and a row measured for one protocol comes from that protocol.
  const auto& table = parameter_table();
  std::vector<std::string> declared;
  for (const auto& e : protocol_registry) {
    if (!e.parameters) continue;
    std::vector<ParamSpec> rows;
    e.parameters(rows);
    ASSERT_FALSE(rows.empty()) << e.name;
    for (const auto& r : rows) {
      EXPECT_EQ(r.section, "run") << r.key;
      EXPECT_TRUE(r.measurement.empty() || r.measurement == e.name) << r.key;
      declared.push_back(r.section + "." + r.key);
    }
  }
  std::vector<std::string> run_tail;
  for (const auto& r : table)
    if (r.section == "run") run_tail.push_back(r.section + "." + r.key);
  ASSERT_GE(run_tail.size(), declared.size());
  run_tail.erase(run_tail.begin(), run_tail.end() - static_cast<std::ptrdiff_t>(declared.size()));
  EXPECT_EQ(run_tail, declared);
  // B's rows are there (e.g. the ramp) and B's measured rows are all B's own.
  EXPECT_NE(std::find(declared.begin(), declared.end(), "run.ramp_fraction"), declared.end());
  for (const auto& r : table) {
    if (r.section == "run" && r.measurement == "B") {
      EXPECT_NE(std::find(declared.begin(), declared.end(), "run." + r.key), declared.end()) << r.key;
    }
  }
}

TEST(ProtocolTable, TheAnalysisReadsRolesAndOutcomesFromTheRows) {
  // The analysis never names a protocol or a status: each row says what it measures and which of
  // its statuses mean rest, still mobile and failure, and those are statuses it lists.
  int cessation = 0, onset = 0;
  for (const auto& e : protocol_registry) {
    const auto statuses = statuses_of(e);
    for (const char* s : {e.rest, e.mobile, e.failed}) {
      if (s) {
        EXPECT_NE(std::find(statuses.begin(), statuses.end(), s), statuses.end()) << e.name << s;
      }
    }
    EXPECT_EQ(role_of(e.name), e.role);
    cessation += e.role == StudyRole::Cessation;
    onset += e.role == StudyRole::Onset;
    if (e.role == StudyRole::Cessation) {
      EXPECT_EQ(outcome_of(e.name, e.rest), RunOutcome::Rest);
      EXPECT_EQ(outcome_of(e.name, e.mobile), RunOutcome::Mobile);
    }
    if (e.role == StudyRole::Onset) {
      EXPECT_EQ(outcome_of(e.name, e.failed), RunOutcome::Failed);
    }
    for (const auto& s : statuses) {
      const bool named = (e.rest && s == e.rest) || (e.mobile && s == e.mobile) ||
                         (e.failed && s == e.failed);
      if (!named) {
        EXPECT_EQ(outcome_of(e.name, s), RunOutcome::Other) << e.name << " " << s;
      }
    }
  }
  EXPECT_EQ(cessation, 1);
  EXPECT_EQ(onset, 1);
  EXPECT_EQ(role_of("no such protocol"), StudyRole::None);
  EXPECT_EQ(outcome_of("no such protocol", "stopped"), RunOutcome::Other);
}

TEST(ProtocolTable, AProtocolsOwnResultsAreInTheSchemaMarkedWithIt) {
  // B's Θ_f and the events, A's t_stop: declared in the protocols' rows, listed by the schema of
  // summary.json (and so the catalog's columns and docs/formats.md) under that protocol.
  int own = 0;
  for (const auto& e : protocol_registry) {
    if (!e.results) continue;
    std::vector<ResultField> fields;
    e.results(fields);
    for (const auto& f : fields) {
      const ResultField* in_schema = result_field(f.path);
      ASSERT_NE(in_schema, nullptr) << f.path;
      EXPECT_EQ(in_schema->protocols, e.name) << f.path;
      ++own;
    }
  }
  EXPECT_GE(own, 6);
  ASSERT_NE(result_field("results.theta_failure"), nullptr);
  EXPECT_EQ(result_field("results.theta_failure")->protocols, "B");
}

TEST(ParamTable, AFreshSetHoldsEveryDefaultAndNothingExplicit) {
  const ParamSet set;
  for (const auto& p : parameter_table()) {
    EXPECT_EQ(set.value(p.name()), p.default_value) << p.name();
    EXPECT_FALSE(set.explicitly_set(p.name())) << p.name();
  }
}

TEST(ParamParsing, TomlSetsValuesWithIntegersAcceptedForReals) {
  const ParamSet set = ParamSet::from_toml_string(
      "[system]\nn = 50\nwidth = 12\n[model]\ntheta = 0.25\nreference_diameter = \"mean\"\n"
      "[output]\nprofile_times = [1, 2.5]\ntrajectory_forces = true\n",
      "t.toml");
  EXPECT_EQ(set.integer("system.n"), 50);
  EXPECT_EQ(set.real("system.width"), 12.0);  // an integer where a real is expected
  EXPECT_EQ(set.real("model.theta"), 0.25);
  EXPECT_EQ(set.string("model.reference_diameter"), "mean");
  EXPECT_EQ(set.real_list("output.profile_times"), (std::vector<double>{1.0, 2.5}));
  EXPECT_TRUE(set.boolean("output.trajectory_forces"));
  EXPECT_TRUE(set.explicitly_set("system.width"));
  EXPECT_FALSE(set.explicitly_set("system.seed"));
}

// A TOML list of names where a parameter takes names (output.timeseries_columns) is read as the
// space-separated string; a list of names where reals are expected, or a mixed list, is refused.
TEST(ParamParsing, AListOfNamesIsTheStringOfTheNames) {
  const ParamSet set = ParamSet::from_toml_string(
      "[output]\ntimeseries_columns = [\"mean_vx\", \"kinetic_energy\"]\n", "t.toml");
  EXPECT_EQ(set.string("output.timeseries_columns"), "mean_vx kinetic_energy");
  const std::string reals = error_of([] {
    ParamSet::from_toml_string("[output]\nprofile_times = [\"a\"]\n", "t.toml");
  });
  EXPECT_TRUE(contains(reals, "output.profile_times")) << reals;
  const std::string mixed = error_of([] {
    ParamSet::from_toml_string("[output]\ntimeseries_columns = [\"a\", 1]\n", "t.toml");
  });
  EXPECT_TRUE(contains(mixed, "a list of reals or a list of names")) << mixed;
}

TEST(ParamParsing, ErrorsNameTheFileLineAndParameter) {
  std::string e = error_of([] { ParamSet::from_toml_string("[system]\n\nwidht = 3\n", "c.toml"); });
  EXPECT_TRUE(contains(e, "c.toml:3")) << e;
  EXPECT_TRUE(contains(e, "did you mean 'system.width'")) << e;
  e = error_of([] { ParamSet::from_toml_string("[model]\ntheta = \"high\"\n", "c.toml"); });
  EXPECT_TRUE(contains(e, "c.toml:2")) << e;
  EXPECT_TRUE(contains(e, "model.theta")) << e;
  e = error_of([] { ParamSet::from_toml_string("theta = 1\n", "c.toml"); });
  EXPECT_TRUE(contains(e, "must be a section")) << e;
  e = error_of([] { ParamSet::from_toml_string("[model\n", "c.toml"); });
  EXPECT_TRUE(contains(e, "c.toml:1: TOML syntax error")) << e;
}

TEST(ParamParsing, SetAssignmentsParseByTheParametersKind) {
  ParamSet set;
  set.set_from_assignment(" system.n = 64 ");
  set.set_from_assignment("model.phi_wall=exclude");  // a bare string
  set.set_from_assignment("output.profile_times=[3, 4]");
  set.set_from_assignment("model.v_thresh=inf");
  EXPECT_EQ(set.integer("system.n"), 64);
  EXPECT_EQ(set.string("model.phi_wall"), "exclude");
  EXPECT_EQ(set.real_list("output.profile_times"), (std::vector<double>{3.0, 4.0}));
  EXPECT_TRUE(std::isinf(set.real("model.v_thresh")));
  EXPECT_TRUE(contains(error_of([&] { set.set_from_assignment("system.n"); }), "section.key=value"));
  EXPECT_TRUE(contains(error_of([&] { set.set_from_assignment("system.n=3\nsystem.seed=4"); }),
                       "spans lines"));
  EXPECT_TRUE(contains(error_of([&] { set.set_from_assignment("system.n=many"); }), "integer"));
  EXPECT_TRUE(contains(error_of([&] { set.set_from_assignment("theta=0.2"); }),
                       "did you mean 'model.theta'"));
}

TEST(ParamRanges, OpenAndClosedBoundsAreHonoured) {
  ParamSet set;
  // system.width: (0, inf) — open below, finite only.
  EXPECT_NE(error_of([&] { set.set("system.width", 0.0); }), "");
  EXPECT_EQ(error_of([&] { set.set("system.width", 1e-9); }), "");
  EXPECT_TRUE(contains(error_of([&] {
                         set.set("system.width", std::numeric_limits<double>::infinity());
                       }),
                       "must be finite"));
  // model.theta: [0, inf) — zero allowed.
  EXPECT_EQ(error_of([&] { set.set("model.theta", 0.0); }), "");
  EXPECT_TRUE(contains(error_of([&] { set.set("model.theta", -1e-12); }), "out of range [0.0, inf)"));
  // system.size_ratio: [1, 10] — both ends allowed.
  EXPECT_EQ(error_of([&] { set.set("system.size_ratio", 1.0); }), "");
  EXPECT_EQ(error_of([&] { set.set("system.size_ratio", 10.0); }), "");
  EXPECT_NE(error_of([&] { set.set("system.size_ratio", 10.5); }), "");
  // NaN is never in range.
  EXPECT_NE(error_of([&] { set.set("model.b", std::nan("")); }), "");
  // Integers: whole numbers only.
  EXPECT_EQ(error_of([&] { set.set("system.n", 40.0); }), "");
  EXPECT_EQ(set.integer("system.n"), 40);
  EXPECT_TRUE(contains(error_of([&] { set.set("system.n", 40.5); }), "expected an integer"));
  EXPECT_NE(error_of([&] { set.set("system.n", std::int64_t{1}); }), "");  // below 2
  // Choices.
  EXPECT_TRUE(contains(error_of([&] { set.set("run.protocol", std::string("C")); }),
                       "one of: fixed A B schedule"));
  // The wrong kind.
  EXPECT_TRUE(contains(error_of([&] { set.set("model.theta", std::string("x")); }),
                       "expected real"));
}

TEST(ParamRanges, RangeTextShowsOpenClosedAndInfiniteEnds) {
  EXPECT_EQ(spec("system.width").range_text(), "(0.0, inf)");
  EXPECT_EQ(spec("model.v_thresh").range_text(), "(0.0, inf]");  // inf allowed
  EXPECT_EQ(spec("system.size_ratio").range_text(), "[1.0, 10.0]");
  EXPECT_EQ(spec("run.protocol").range_text(), "one of: fixed A B schedule");
  EXPECT_EQ(spec("output.trajectory_forces").range_text(), "true or false");
  EXPECT_EQ(spec("output.profile_times").range_text(), "each in [0.0, inf)");
}

TEST(ParamValues, FormatIsCanonicalAndTheResolvedTomlReadsBack) {
  EXPECT_EQ(format_value(ParamValue{1.0}), "1.0");
  EXPECT_EQ(format_value(ParamValue{0.1}), "0.1");
  EXPECT_EQ(format_value(ParamValue{std::numeric_limits<double>::infinity()}), "inf");
  EXPECT_EQ(format_value(ParamValue{std::int64_t{7}}), "7");
  EXPECT_EQ(format_value(ParamValue{true}), "true");
  EXPECT_EQ(format_value(ParamValue{std::vector<double>{1.0, 2.5}}), "[1.0, 2.5]");
  ParamSet set;
  set.set_from_assignment("model.theta=0.1234567890123456789");
  set.set_from_assignment("run.start_from=some dir/with \"quotes\"");
  set.set_from_assignment("output.profile_times=[0.5, 1e-7]");
  set.set_from_assignment("model.v_thresh=inf");
  const ParamSet back = ParamSet::from_toml_string(set.to_toml(), "resolved.toml");
  EXPECT_TRUE(back == set);
  EXPECT_EQ(back.string("run.start_from"), "some dir/with \"quotes\"");
}

TEST(Spelling, EditDistanceIsTheLevenshteinDistance) {
  EXPECT_EQ(edit_distance("", ""), 0u);
  EXPECT_EQ(edit_distance("", "abc"), 3u);
  EXPECT_EQ(edit_distance("abc", ""), 3u);
  EXPECT_EQ(edit_distance("width", "width"), 0u);
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);  // two substitutions and an insertion
  EXPECT_EQ(edit_distance("sitting", "kitten"), 3u);
  EXPECT_EQ(edit_distance("widht", "width"), 2u);  // a transposition is two edits
  EXPECT_EQ(edit_distance("flaw", "lawn"), 2u);
}

TEST(Spelling, ClosestNameAndClosestParameter) {
  EXPECT_EQ(closest_name("replica", {"name", "replicas", "seed"}), "replicas");
  EXPECT_EQ(closest_name("x", {}), "");
  EXPECT_EQ(closest_name("ab", {"ax", "xb"}), "ax");  // the first of equals
  EXPECT_EQ(unknown_param_hint("system.widht"), "did you mean 'system.width'?");
  EXPECT_EQ(unknown_param_hint("model.t_max"), "did you mean 'run.t_max'?");  // in the wrong section
  // Nothing close: no suggestion ("fluid.foo" is no misspelling of "system.n").
  EXPECT_EQ(unknown_param_hint("fluid.foo"),
            "no parameter is close to it; `shields params` lists them all");
  // Long keys: the shortcut gives what the distances give, on both sides of its length.
  std::size_t longest = 0;
  for (const auto& p : shields::parameter_table()) longest = std::max(longest, p.name().size());
  for (const std::size_t length : {2 * longest + 1, 2 * longest + 2, std::size_t{100000}}) {
    const std::string key = "run.t_max" + std::string(length - 5, 'x');  // the key: t_max + x...
    EXPECT_EQ(unknown_param_hint(key), "no parameter is close to it; `shields params` lists them all")
        << length;
  }
}
