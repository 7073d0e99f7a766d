// run/run_checkpoint.cpp and run/run_outputs.cpp: a checkpoint whose checksum is valid
// but whose content is not a bed of its configuration is refused before anything is written.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <functional>
#include <limits>

#include "reliability.hpp"
#include "shields/engine/contact_history.hpp"
#include "shields/io/checkpoint.hpp"
#include "shields/run/run_checkpoint.hpp"

namespace fs = std::filesystem;
using namespace shields;
using shields::test::contains;
using shields::test::shields_cli;

namespace {

using Forge = std::function<void(io::Checkpoint&)>;

// A run stopped at step 2000, after its row at t = 1 (frictional with `friction`), its checkpoint changed by `forge` and
// written again with a valid checksum; returns the resume's exit status and stderr, and checks
// that the refusal changed no file.
std::pair<int, std::string> resume_forged(const std::string& name, const Forge& forge,
                                          bool friction = false) {
  std::string text = test::small_config;
  if (friction) text.replace(text.find("[model]\n"), 8, "[model]\nfriction = 0.5\n");
  const auto cfg = test::write_config("forge_" + name, text);
  const fs::path out = test::fresh_dir("forge_" + name);
  EXPECT_EQ(shields_cli("run " + cfg.string() + " -q --stop-at-step 2000 --out " + out.string()),
            exit_interrupted);
  io::Checkpoint c = io::read_checkpoint(out / "checkpoint.bin");
  forge(c);
  io::write_checkpoint(out / "checkpoint.bin", c);
  const std::string before = test::read_text(out / "timeseries.csv");
  std::string err;
  const int rc = shields_cli("run --resume " + out.string() + " -q", &err);
  EXPECT_EQ(test::read_text(out / "timeseries.csv"), before) << name;
  EXPECT_FALSE(fs::exists(out / "summary.json")) << name;
  return {rc, err};
}

template <class T>
void set_element(io::Checkpoint& c, const std::string& key, std::size_t i, T value) {
  auto v = c.section("state").get_vector<T>(key);
  v.at(i) = value;
  c.section("state").put_vector(key, v);
}

}  // namespace

TEST(ReliabilityCheckpointContent, ForgedContentWithAValidChecksumIsRefused) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::tuple<std::string, Forge, std::string>> cases = {
      {"width_negative", [](io::Checkpoint& c) { c.section("state").put<double>("width", -10.0); },
       "its width -10 is not its configuration's system.width = 10"},
      {"width_other", [](io::Checkpoint& c) { c.section("state").put<double>("width", 9.0); },
       "system.width = 10"},
      {"width_nan", [&](io::Checkpoint& c) { c.section("state").put<double>("width", nan); },
       "is not its configuration's system.width"},
      {"step_negative", [](io::Checkpoint& c) { c.section("run").put<std::int64_t>("step", -5); },
       "step -5 is negative"},
      {"step_zero", [](io::Checkpoint& c) { c.section("run").put<std::int64_t>("step", 0); },
       "a run at step 0 cannot have made it"},
      {"step_zero_builds",
       [](io::Checkpoint& c) {
         c.section("run").put<std::int64_t>("step", 0);
         c.section("run").put<std::int64_t>("neighbor_list_builds", 1);
         c.section("outputs").put<std::int64_t>("profile_snapshots", 1);
         c.section("outputs").put<std::int64_t>("trajectory_frames", 0);
       },
       "the checkpoint's step does not belong to these files"},
      {"theta_negative", [](io::Checkpoint& c) { c.section("run").put<double>("theta", -1.0); },
       "its Θ = -1"},
      {"duplicate_id", [](io::Checkpoint& c) { set_element<std::int64_t>(c, "id", 1, c.section("state").get_vector<std::int64_t>("id")[0]); },
       "grain ids are not 0 to 39 each once"},
      {"y_below", [](io::Checkpoint& c) { set_element<double>(c, "y", 3, -5.0); },
       "below the bottom wall"},
      {"x_nan", [&](io::Checkpoint& c) { set_element<double>(c, "x", 3, nan); }, "not finite"},
      {"x_far", [](io::Checkpoint& c) { set_element<double>(c, "x", 3, 263954.0); },
       "grain id"},
  };
  for (const auto& [name, forge, message] : cases) {
    const auto [rc, err] = resume_forged(name, forge);
    EXPECT_EQ(rc, exit_bad_input) << name << ": " << err;
    EXPECT_TRUE(contains(err, message)) << name << ": " << err;
  }
}

TEST(ReliabilityCheckpointContent, ForgedContactsAreRefused) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto with_contact = [](std::int64_t second, double spring) {
    return [=](io::Checkpoint& c) {
      auto entries = c.section("contacts").get_vector<KeyedContact>("entries");
      KeyedContact k;
      k.first = 0;
      k.second = second;
      k.history.spring = spring;
      entries.push_back(k);
      c.section("contacts").put_vector("entries", entries);
    };
  };
  for (const auto& [name, forge, message] :
       std::vector<std::tuple<std::string, Forge, std::string>>{
           {"contact_99999", with_contact(99999, 0.0), "a contact names grains 0 and 99999"},
           {"spring_nan", with_contact(1, nan), "has spring nan"},
           {"spring_huge", with_contact(1, 1e300), "has spring 1e+300"}}) {
    const auto [rc, err] = resume_forged(name, forge, true);
    EXPECT_EQ(rc, exit_bad_input) << name << ": " << err;
    EXPECT_TRUE(contains(err, message)) << name << ": " << err;
  }
}

TEST(ReliabilityCheckpointContent, TheLibraryRefusesWhatTheResumeRefuses) {
  const auto cfg = test::write_config("forge_lib", test::small_config);
  const fs::path out = test::fresh_dir("forge_lib");
  ASSERT_EQ(shields_cli("run " + cfg.string() + " -q --stop-at-step 50 --out " + out.string()),
            exit_interrupted);
  io::Checkpoint c = io::read_checkpoint(out / "checkpoint.bin");
  set_element<double>(c, "x", 0, std::numeric_limits<double>::quiet_NaN());
  io::write_checkpoint(out / "nan.bin", c);
  // Python's Simulation.from_checkpoint reads through read_run_checkpoint.
  EXPECT_TRUE(contains(test::error_of([&] { read_run_checkpoint(out / "nan.bin"); }), "not finite"));
  EXPECT_NO_THROW(read_run_checkpoint(out / "checkpoint.bin"));
}

namespace {

// The checkpoint without the value `key` of section `name` (the API only adds values).
io::Checkpoint without_value(const io::Checkpoint& c, const std::string& name,
                             const std::string& key) {
  io::Checkpoint out;
  out.source = c.source;
  for (const auto& [section, values] : c.sections()) {
    out.section(section);
    for (const auto& [k, v] : values.values())
      if (!(section == name && k == key)) out.section(section).set_raw(k, v);
  }
  return out;
}

}  // namespace

// Issue 37, group 1: a state section without "omega" or with an empty one crashed the resume
// (rc 139) and Python's Simulation.from_checkpoint; frictional and frictionless.
TEST(ReliabilityCheckpointContent, AMissingOrEmptyOmegaIsNoCrash) {
  for (const bool friction : {false, true}) {
    const std::string tag = friction ? "_friction" : "";
    // Missing: the grains do not spin (ω = 0), as the format says; the run resumes.
    {
      const auto cfg_text = friction ? std::string(test::small_config).replace(
                                           std::string(test::small_config).find("[model]\n"), 8,
                                           "[model]\nfriction = 0.5\n")
                                     : std::string(test::small_config);
      const auto cfg = test::write_config("omega_missing" + tag, cfg_text);
      const fs::path out = test::fresh_dir("omega_missing" + tag);
      ASSERT_EQ(shields_cli("run " + cfg.string() + " -q --stop-at-step 1000 --out " +
                            out.string()),
                exit_interrupted);
      io::Checkpoint c = io::read_checkpoint(out / "checkpoint.bin");
      io::write_checkpoint(out / "checkpoint.bin", without_value(c, "state", "omega"));
      EXPECT_NO_THROW(read_run_checkpoint(out / "checkpoint.bin"));
      std::string err;
      EXPECT_EQ(shields_cli("run --resume " + out.string() + " -q", &err), exit_ok) << err;
    }
    // Empty: a value per grain is missing; refused naming the arrays' sizes.
    const auto [rc, err] = resume_forged(
        "omega_empty" + tag,
        [](io::Checkpoint& c) { c.section("state").put_vector("omega", std::vector<double>{}); },
        friction);
    EXPECT_EQ(rc, exit_bad_input) << err;
    EXPECT_TRUE(contains(err, "omega 0")) << err;
  }
}

// Issue 37, group 4: checkpoint values no run produces.
TEST(ReliabilityCheckpointContent, ValuesNoRunProducesAreRefused) {
  const std::vector<std::tuple<std::string, Forge, std::string, bool>> cases = {
      {"omega_huge", [](io::Checkpoint& c) { set_element<double>(c, "omega", 2, 1e300); },
       "grain id", true},
      {"vx_huge", [](io::Checkpoint& c) { set_element<double>(c, "vx", 2, 1e9); }, "grain id",
       false},
      {"profile_snapshots",
       [](io::Checkpoint& c) { c.section("outputs").put<std::int64_t>("profile_snapshots", -3); },
       "profile snapshot count = -3", false},
      {"builds",
       [](io::Checkpoint& c) { c.section("run").put<std::int64_t>("neighbor_list_builds", -1); },
       "neighbour-list build count -1", false},
      {"frames",
       [](io::Checkpoint& c) { c.section("outputs").put<std::int64_t>("trajectory_frames", -2); },
       "trajectory frame count = -2", false},
  };
  for (const auto& [name, forge, message, friction] : cases) {
    const auto [rc, err] = resume_forged(name, forge, friction);
    EXPECT_EQ(rc, exit_bad_input) << name << ": " << err;
    EXPECT_TRUE(contains(err, message)) << name << ": " << err;
  }
}

// Issue 37, group 4: an embedded configuration that is not config.toml's (friction 0 inside,
// config.toml 0.5), and a config.toml edited, emptied, garbage or a fifo, are refused; a
// deleted one is restored from the checkpoint.
TEST(ReliabilityCheckpointContent, ConfigTomlMustBeTheCheckpointsConfiguration) {
  const auto cfg = test::write_config("cfgcheck", test::small_config);
  auto stopped = [&](const std::string& name) {
    const fs::path out = test::fresh_dir("cfgcheck_" + name);
    EXPECT_EQ(shields_cli("run " + cfg.string() + " -q --stop-at-step 500 --out " + out.string()),
              exit_interrupted);
    return out;
  };
  auto refused = [&](const fs::path& out, const std::string& message) {
    const std::string before = test::read_text(out / "timeseries.csv");
    std::string err;
    EXPECT_EQ(shields_cli("run --resume " + out.string() + " -q", &err, "timeout -s KILL 60 "),
              exit_bad_input)
        << out << ": " << err;
    EXPECT_TRUE(contains(err, message)) << out << ": " << err;
    EXPECT_EQ(test::read_text(out / "timeseries.csv"), before);
    EXPECT_FALSE(fs::exists(out / "summary.json"));
  };
  {
    const fs::path out = stopped("edited");
    std::string text = test::read_text(out / "config.toml");
    text.replace(text.find("theta = 0.3"), 11, "theta = 0.9");
    test::write_text(out / "config.toml", text);
    refused(out, "model.theta is 0.9 there, 0.3 in the checkpoint");
    EXPECT_EQ(test::read_text(out / "config.toml"), text);  // the edit is kept
  }
  {
    const fs::path out = stopped("embedded");
    io::Checkpoint c = io::read_checkpoint(out / "checkpoint.bin");
    ParamSet p = ParamSet::from_toml_string(io::get_run(c).config_toml, "x");
    p.set_from_assignment("model.friction=0.5");
    c.section("run").put_string("config_toml", p.to_toml());
    c.section("contacts").put_vector("entries", std::vector<KeyedContact>{});
    io::write_checkpoint(out / "checkpoint.bin", c);
    refused(out, "model.friction is 0.0 there, 0.5 in the checkpoint");
  }
  {
    const fs::path out = stopped("empty");
    test::write_text(out / "config.toml", "");
    refused(out, "config.toml is not the configuration the run was started with");
  }
  {
    const fs::path out = stopped("garbage");
    test::write_text(out / "config.toml", "\x01\x02 not toml [[[");
    refused(out, "it is not a configuration");
  }
  {
    const fs::path out = stopped("fifo");
    fs::remove(out / "config.toml");
    ASSERT_EQ(::mkfifo((out / "config.toml").c_str(), 0644), 0);
    refused(out, "it is a fifo, not a regular file");
  }
  {
    const fs::path out = stopped("deleted");
    const std::string text = test::read_text(out / "config.toml");
    fs::remove(out / "config.toml");
    std::string err;
    EXPECT_EQ(shields_cli("run --resume " + out.string() + " -q", &err), exit_ok) << err;
    EXPECT_EQ(test::read_text(out / "config.toml"), text);
  }
}
