// Keyed checkpoints (io/checkpoint.hpp): sections and values round-trip; a missing or mistyped
// value and a version-1 file are refused with messages naming what is wrong.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <fstream>
#include <string>

#include "../support/support.hpp"
#include "shields/io/binary.hpp"
#include "shields/io/checkpoint.hpp"
#include "shields/base/error.hpp"

namespace fs = std::filesystem;
using shields::Error;
using shields::io::Checkpoint;

namespace {

// checkpoint.bin in a new empty directory.
fs::path checkpoint_in(const std::string& name) {
  const fs::path d = shields::test::fresh_dir(name);
  fs::create_directories(d);
  return d / "checkpoint.bin";
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Checkpoint, SectionsAndValuesRoundTripThroughTheFile) {
  const fs::path p = checkpoint_in("ckpt_roundtrip");
  Checkpoint c;
  c.section("a").put<std::int64_t>("step", -42);
  c.section("a").put_string("text", std::string("x\0y", 3));
  c.section("b.c").put_vector<double>("v", {1.5, -2.25, 1e300});
  c.section("b.c").put_vector<std::uint8_t>("empty", {});
  c.section("nothing");
  shields::io::write_checkpoint(p, c);
  const Checkpoint r = shields::io::read_checkpoint(p);
  EXPECT_EQ(r.sections().size(), 3u);
  EXPECT_EQ(r.section("a").get<std::int64_t>("step"), -42);
  EXPECT_EQ(r.section("a").get_string("text"), std::string("x\0y", 3));
  EXPECT_EQ(r.section("b.c").get_vector<double>("v"), (std::vector<double>{1.5, -2.25, 1e300}));
  EXPECT_TRUE(r.section("b.c").get_vector<std::uint8_t>("empty").empty());
  EXPECT_TRUE(r.has_section("nothing"));
  EXPECT_TRUE(r.section("nothing").values().empty());
}

TEST(Checkpoint, MissingSectionsAndMistypedValuesAreNamed) {
  const fs::path p = checkpoint_in("ckpt_missing");
  Checkpoint c;
  c.section("run").put<double>("theta", 0.5);
  shields::io::write_checkpoint(p, c);
  const Checkpoint r = shields::io::read_checkpoint(p);
  std::string m = message_of([&] { r.section("protocol.Z"); });
  EXPECT_NE(m.find("no section 'protocol.Z'"), std::string::npos) << m;
  m = message_of([&] { r.section("run").get<double>("step"); });
  EXPECT_NE(m.find("section 'run'"), std::string::npos) << m;
  EXPECT_NE(m.find("'step'"), std::string::npos) << m;
  m = message_of([&] { r.section("run").get<std::int32_t>("theta"); });
  EXPECT_NE(m.find("'theta'"), std::string::npos) << m;
  m = message_of([&] { r.section("run").get_vector<float>("theta"); });
  EXPECT_NE(m.find("'theta'"), std::string::npos) << m;
}

TEST(Checkpoint, AVersionOneCheckpointIsRefusedSayingSo) {
  // The fixed record of version 1 behind the same magic: refused before its payload is read.
  const fs::path p = checkpoint_in("ckpt_v1");
  shields::io::BinaryWriter w;
  w.put_string("[system]\nn = 2\n");
  w.put<std::int64_t>(10);
  w.write_file(p, "SHLDCKPT", 1);
  const std::string m = message_of([&] { shields::io::read_checkpoint(p); });
  EXPECT_NE(m.find("version-1 checkpoint"), std::string::npos) << m;
  EXPECT_NE(m.find(p.string()), std::string::npos) << m;
}

TEST(Checkpoint, RunAndStateSectionsRoundTrip) {
  const fs::path p = checkpoint_in("ckpt_state");
  shields::State s = shields::test::make_state(7.0, {{1, 2, 3, 4, 0}, {5, 6, 7, 8, 1}});
  s.id = {11, 3};
  Checkpoint c;
  shields::io::put_run(c, {"[model]\ntheta = 0.2\n", 123, 0.01, 0.2, 9.5});
  shields::io::put_state(c, s, {1.1, 5.1}, {2.1, 6.1});
  shields::io::write_checkpoint(p, c);
  const Checkpoint r = shields::io::read_checkpoint(p);
  const auto run = shields::io::get_run(r);
  EXPECT_EQ(run.config_toml, "[model]\ntheta = 0.2\n");
  EXPECT_EQ(run.step, 123);
  EXPECT_EQ(run.dt, 0.01);
  EXPECT_EQ(run.theta, 0.2);
  EXPECT_EQ(run.wall_seconds, 9.5);
  const auto st = shields::io::get_state(r);
  EXPECT_EQ(st.state.width, 7.0);
  EXPECT_EQ(st.state.x, s.x);
  EXPECT_EQ(st.state.vy, s.vy);
  EXPECT_EQ(st.state.species, s.species);
  EXPECT_EQ(st.state.id, s.id);
  EXPECT_EQ(st.list_y, (std::vector<double>{2.1, 6.1}));
}
