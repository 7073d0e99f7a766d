#pragma once
// Checkpoints: everything needed to continue a run bit for bit (docs/model.md; DESIGN.md, MercuryDPM).
//
// A checkpoint is a checksummed binary file (io/binary.hpp, format version 2) holding named
// sections, each a set of named values. Every owner writes and reads its own section, so a new
// owner (a protocol, a contact history, output checksums) adds a section or a key without a format
// change:
//   "run"         the resolved configuration, step, dt, Θ and the wall time so far (this file)
//   "state"       the grains in internal order and the neighbour list's reference positions (this file)
//   "outputs"     sizes of the append-only output files (run/run_outputs.cpp)
//   "protocol.X"  the state of protocol X (run/protocol_*.cpp)
//   "contacts"    the tangential springs of a frictional run (below)
//   "fluid"       the fluid column of a coupled-fluid run (run/run_checkpoint.cpp)
// A value is stored with its element size, so reading it as another type fails with the section and
// key named. Version-1 checkpoints (one fixed record, before sections) are refused with a message
// saying so.
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <type_traits>
#include <vector>

#include "shields/engine/contact_history.hpp"
#include "shields/engine/state.hpp"

namespace shields::io {

inline constexpr std::uint32_t checkpoint_version = 2;

class CheckpointSection {
 public:
  CheckpointSection() = default;
  explicit CheckpointSection(std::string label) : label_(std::move(label)) {}

  template <class T>
  void put(const std::string& key, const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    set(key, sizeof(T), &v, sizeof(T));
  }
  template <class T>
  void put_vector(const std::string& key, const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    set(key, sizeof(T), v.data(), v.size() * sizeof(T));
  }
  void put_string(const std::string& key, const std::string& s) { set(key, 1, s.data(), s.size()); }

  bool has(const std::string& key) const { return values_.count(key) != 0; }
  template <class T>
  T get(const std::string& key) const {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::string& b = bytes(key, sizeof(T), true);
    T v;
    std::memcpy(&v, b.data(), sizeof(T));
    return v;
  }
  template <class T>
  std::vector<T> get_vector(const std::string& key) const {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::string& b = bytes(key, sizeof(T), false);
    std::vector<T> v(b.size() / sizeof(T));
    if (!v.empty()) std::memcpy(v.data(), b.data(), b.size());
    return v;
  }
  std::string get_string(const std::string& key) const { return bytes(key, 1, false); }

  // Serialisation of the whole section (used by write_checkpoint / read_checkpoint).
  struct Value {
    std::uint32_t element_size = 0;
    std::string bytes;
  };
  const std::map<std::string, Value>& values() const { return values_; }
  void set_raw(const std::string& key, Value v) { values_[key] = std::move(v); }

 private:
  void set(const std::string& key, std::size_t element_size, const void* data, std::size_t n);
  // The bytes of `key`; throws naming the section and key if it is missing or of another type.
  const std::string& bytes(const std::string& key, std::size_t element_size, bool scalar) const;
  std::string label_;  // "'<file>', section '<name>'" for messages
  std::map<std::string, Value> values_;
};

class Checkpoint {
 public:
  // The section `name`, created empty if absent.
  CheckpointSection& section(const std::string& name);
  // The section `name`; throws naming the file and the section if the checkpoint has none.
  const CheckpointSection& section(const std::string& name) const;
  bool has_section(const std::string& name) const { return sections_.count(name) != 0; }
  const std::map<std::string, CheckpointSection>& sections() const { return sections_; }

  std::string source;  // the file it was read from (messages)

 private:
  std::map<std::string, CheckpointSection> sections_;
};

void write_checkpoint(const std::filesystem::path& path, const Checkpoint& c);
Checkpoint read_checkpoint(const std::filesystem::path& path);

// The "run" section.
struct RunInfo {
  std::string config_toml;  // the resolved configuration the run was started with
  std::int64_t step = 0;
  double dt = 0;
  double theta = 0;
  double wall_seconds = 0;
};
void put_run(Checkpoint& c, const RunInfo& r);
RunInfo get_run(const Checkpoint& c);

// The "state" section: grains in internal order (with their angular velocities, key "omega"; a
// section without it gives ω = 0), and the positions of the last neighbour-list build.
struct StateRecord {
  State state;
  std::vector<double> list_x, list_y;
};
void put_state(Checkpoint& c, const State& internal, const std::vector<double>& list_x,
               const std::vector<double>& list_y);
StateRecord get_state(const Checkpoint& c);

// The "contacts" section of a frictional run: the tangential springs keyed by grain ids
// (Simulation::keyed_history, docs/model.md "Friction"). Absent for frictionless runs.
void put_contacts(Checkpoint& c, const std::vector<KeyedContact>& contacts);
std::vector<KeyedContact> get_contacts(const Checkpoint& c);

}  // namespace shields::io
