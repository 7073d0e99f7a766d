#include "shields/io/checkpoint.hpp"

#include <fstream>

#include <fmt/format.h>

#include "shields/io/binary.hpp"
#include "shields/base/error.hpp"
#include "shields/base/durable_file.hpp"

namespace shields::io {

namespace {
constexpr char magic[8] = {'S', 'H', 'L', 'D', 'C', 'K', 'P', 'T'};

// The format version in a file's header, or 0 if it is too short or not a checkpoint (the reader
// then says why).
std::uint32_t header_version(const std::filesystem::path& path) {
  check_input_file(path, "checkpoint");  // a fifo would block the open below
  std::ifstream in(path, std::ios::binary);
  char head[12] = {};
  if (!in.read(head, sizeof head) || std::memcmp(head, magic, 8) != 0) return 0;
  std::uint32_t v;
  std::memcpy(&v, head + 8, sizeof v);
  return v;
}
}  // namespace

void CheckpointSection::set(const std::string& key, std::size_t element_size, const void* data,
                            std::size_t n) {
  Value& v = values_[key];
  v.element_size = static_cast<std::uint32_t>(element_size);
  v.bytes.assign(static_cast<const char*>(data), n);
}

const std::string& CheckpointSection::bytes(const std::string& key, std::size_t element_size,
                                            bool scalar) const {
  const auto it = values_.find(key);
  if (it == values_.end()) throw Error(fmt::format("checkpoint {}: no value '{}'", label_, key));
  const Value& v = it->second;
  if (v.element_size != element_size || (scalar && v.bytes.size() != element_size) ||
      v.bytes.size() % element_size != 0)
    throw Error(fmt::format("checkpoint {}: value '{}' has {} bytes of {}-byte elements, expected {}",
                            label_, key, v.bytes.size(), v.element_size,
                            scalar ? fmt::format("one {}-byte value", element_size)
                                   : fmt::format("{}-byte elements", element_size)));
  return v.bytes;
}

CheckpointSection& Checkpoint::section(const std::string& name) {
  auto it = sections_.find(name);
  if (it == sections_.end())
    it = sections_.emplace(name, CheckpointSection(fmt::format("'{}', section '{}'", source, name)))
             .first;
  return it->second;
}

const CheckpointSection& Checkpoint::section(const std::string& name) const {
  const auto it = sections_.find(name);
  if (it == sections_.end())
    throw Error(fmt::format("checkpoint '{}' has no section '{}'", source, name));
  return it->second;
}

// Payload: section count; per section its name and value count; per value its key, element size
// and bytes.
void write_checkpoint(const std::filesystem::path& path, const Checkpoint& c) {
  BinaryWriter w;
  w.put<std::uint64_t>(c.sections().size());
  for (const auto& [name, section] : c.sections()) {
    w.put_string(name);
    w.put<std::uint64_t>(section.values().size());
    for (const auto& [key, value] : section.values()) {
      w.put_string(key);
      w.put(value.element_size);
      w.put_string(value.bytes);
    }
  }
  w.write_file(path, magic, checkpoint_version);
}

Checkpoint read_checkpoint(const std::filesystem::path& path) {
  if (header_version(path) == 1)
    throw Error(fmt::format(
        "'{}' is a version-1 checkpoint, written by an older shields before checkpoints had named "
        "sections; this shields reads version {} only: finish that run with the shields that "
        "started it, or start it again",
        path.string(), checkpoint_version));
  BinaryReader r(path, magic, checkpoint_version);
  Checkpoint c;
  c.source = path.string();
  const auto sections = r.get<std::uint64_t>();
  for (std::uint64_t s = 0; s < sections; ++s) {
    const std::string name = r.get_string();
    if (c.has_section(name))
      throw Error(fmt::format("checkpoint '{}' holds section '{}' twice", c.source, name));
    CheckpointSection& section = c.section(name);
    const auto values = r.get<std::uint64_t>();
    for (std::uint64_t k = 0; k < values; ++k) {
      const std::string key = r.get_string();
      CheckpointSection::Value v;
      v.element_size = r.get<std::uint32_t>();
      v.bytes = r.get_string();
      if (v.element_size == 0 || section.has(key))
        throw Error(fmt::format("checkpoint '{}', section '{}': value '{}' is malformed or twice",
                                c.source, name, key));
      section.set_raw(key, std::move(v));
    }
  }
  if (!r.at_end())
    throw Error(fmt::format("checkpoint '{}' has bytes after its last section", c.source));
  return c;
}

void put_run(Checkpoint& c, const RunInfo& r) {
  CheckpointSection& s = c.section("run");
  s.put_string("config_toml", r.config_toml);
  s.put("step", r.step);
  s.put("dt", r.dt);
  s.put("theta", r.theta);
  s.put("wall_seconds", r.wall_seconds);
}

RunInfo get_run(const Checkpoint& c) {
  const CheckpointSection& s = c.section("run");
  RunInfo r;
  r.config_toml = s.get_string("config_toml");
  r.step = s.get<std::int64_t>("step");
  r.dt = s.get<double>("dt");
  r.theta = s.get<double>("theta");
  r.wall_seconds = s.get<double>("wall_seconds");
  return r;
}

void put_state(Checkpoint& c, const State& internal, const std::vector<double>& list_x,
               const std::vector<double>& list_y) {
  CheckpointSection& s = c.section("state");
  s.put("width", internal.width);
  s.put_vector("x", internal.x);
  s.put_vector("y", internal.y);
  s.put_vector("vx", internal.vx);
  s.put_vector("vy", internal.vy);
  s.put_vector("species", internal.species);
  s.put_vector("id", internal.id);
  s.put_vector("omega", internal.omega);
  s.put_vector("list_x", list_x);
  s.put_vector("list_y", list_y);
}

StateRecord get_state(const Checkpoint& c) {
  const CheckpointSection& s = c.section("state");
  StateRecord r;
  r.state.width = s.get<double>("width");
  r.state.x = s.get_vector<double>("x");
  r.state.y = s.get_vector<double>("y");
  r.state.vx = s.get_vector<double>("vx");
  r.state.vy = s.get_vector<double>("vy");
  r.state.species = s.get_vector<std::uint8_t>("species");
  r.state.id = s.get_vector<std::int64_t>("id");
  r.list_x = s.get_vector<double>("list_x");
  r.list_y = s.get_vector<double>("list_y");
  const std::size_t n = r.state.x.size();
  // Without an "omega" value the grains do not spin (ω = 0); one that is present holds a value per
  // grain, as every other array (an empty one for a bed of grains is refused, not read past).
  if (s.has("omega")) r.state.omega = s.get_vector<double>("omega");
  else r.state.omega.assign(n, 0.0);
  auto sizes = [&] {
    return fmt::format("x {}, y {}, vx {}, vy {}, omega {}, species {}, id {}, list_x {}, "
                       "list_y {}",
                       n, r.state.y.size(), r.state.vx.size(), r.state.vy.size(),
                       r.state.omega.size(), r.state.species.size(), r.state.id.size(),
                       r.list_x.size(), r.list_y.size());
  };
  if (r.state.y.size() != n || r.state.vx.size() != n || r.state.vy.size() != n ||
      r.state.species.size() != n || r.state.id.size() != n || r.list_x.size() != n ||
      r.list_y.size() != n || r.state.omega.size() != n)
    throw Error(fmt::format("checkpoint '{}', section 'state' is inconsistent: its arrays hold "
                            "different numbers of values ({})",
                            c.source, sizes()));
  return r;
}

void put_contacts(Checkpoint& c, const std::vector<KeyedContact>& contacts) {
  c.section("contacts").put_vector("entries", contacts);
}

std::vector<KeyedContact> get_contacts(const Checkpoint& c) {
  if (!c.has_section("contacts")) return {};
  return c.section("contacts").get_vector<KeyedContact>("entries");
}

}  // namespace shields::io
