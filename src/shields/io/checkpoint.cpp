#include "shields/io/checkpoint.hpp"

#include "shields/io/binary.hpp"
#include "shields/model/error.hpp"

namespace shields::io {

namespace {
constexpr char magic[8] = {'S', 'H', 'L', 'D', 'C', 'K', 'P', 'T'};
}

void write_checkpoint(const std::filesystem::path& path, const Checkpoint& c) {
  BinaryWriter w;
  w.put_string(c.config_toml);
  w.put(c.step);
  w.put(c.dt);
  w.put(c.theta);
  w.put(c.state.width);
  w.put_vector(c.state.x);
  w.put_vector(c.state.y);
  w.put_vector(c.state.vx);
  w.put_vector(c.state.vy);
  w.put_vector(c.state.species);
  w.put_vector(c.state.id);
  w.put_vector(c.list_x);
  w.put_vector(c.list_y);
  w.put(c.timeseries_bytes);
  w.put(c.profiles_bytes);
  w.put(c.trajectory_frames);
  w.put(c.profile_snapshots);
  w.put(c.next_profile_time);
  w.put(c.wall_seconds);
  w.put(c.b_mode);
  w.put(c.b_window_end);
  w.put(c.b_crossed);
  w.put(c.b_cross_time);
  w.put(c.b_cross_depth);
  w.put_vector(c.events);
  w.put(c.open_event);
  w.put_vector(c.sample_t);
  w.put_vector(c.sample_v);
  w.write_file(path, magic, checkpoint_version);
}

Checkpoint read_checkpoint(const std::filesystem::path& path) {
  BinaryReader r(path, magic, checkpoint_version);
  Checkpoint c;
  c.config_toml = r.get_string();
  c.step = r.get<std::int64_t>();
  c.dt = r.get<double>();
  c.theta = r.get<double>();
  c.state.width = r.get<double>();
  c.state.x = r.get_vector<double>();
  c.state.y = r.get_vector<double>();
  c.state.vx = r.get_vector<double>();
  c.state.vy = r.get_vector<double>();
  c.state.species = r.get_vector<std::uint8_t>();
  c.state.id = r.get_vector<std::int64_t>();
  c.list_x = r.get_vector<double>();
  c.list_y = r.get_vector<double>();
  c.timeseries_bytes = r.get<std::uint64_t>();
  c.profiles_bytes = r.get<std::uint64_t>();
  c.trajectory_frames = r.get<std::uint64_t>();
  c.profile_snapshots = r.get<std::int64_t>();
  c.next_profile_time = r.get<std::uint64_t>();
  c.wall_seconds = r.get<double>();
  c.b_mode = r.get<std::int32_t>();
  c.b_window_end = r.get<std::int64_t>();
  c.b_crossed = r.get<std::int32_t>();
  c.b_cross_time = r.get<double>();
  c.b_cross_depth = r.get<double>();
  c.events = r.get_vector<ProtocolEvent>();
  c.open_event = r.get<ProtocolEvent>();
  c.sample_t = r.get_vector<double>();
  c.sample_v = r.get_vector<double>();
  const std::size_t n = c.state.x.size();
  if (!r.at_end() || c.state.y.size() != n || c.state.vx.size() != n || c.state.vy.size() != n ||
      c.state.species.size() != n || c.state.id.size() != n || c.list_x.size() != n ||
      c.list_y.size() != n || c.sample_t.size() != c.sample_v.size())
    throw Error("checkpoint '" + path.string() + "' is inconsistent (array sizes differ)");
  return c;
}

}  // namespace shields::io
