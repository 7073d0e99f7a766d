#pragma once
// Checkpoints: everything needed to continue a run bit for bit (MODEL.md; DESIGN.md, MercuryDPM).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "shields/engine/state.hpp"

namespace shields::io {

inline constexpr std::uint32_t checkpoint_version = 1;

struct ProtocolEvent {
  double theta = 0, start = 0, end = -1, failure_depth = 0, first_mobile = -1;
  std::int32_t kind = 0;  // 0 rearrangement, 1 temporary, 2 permanent, -1 open
};

struct Checkpoint {
  std::string config_toml;  // the resolved configuration the run was started with
  std::int64_t step = 0;
  double dt = 0;
  double theta = 0;
  State state;              // internal order
  std::vector<double> list_x, list_y;
  // Output bookkeeping: sizes of the append-only files at the checkpoint.
  std::uint64_t timeseries_bytes = 0, profiles_bytes = 0, trajectory_frames = 0;
  std::int64_t profile_snapshots = 0;
  std::uint64_t next_profile_time = 0;
  double wall_seconds = 0;
  // Protocol B.
  std::int32_t b_mode = 0;
  std::int64_t b_window_end = 0;
  std::int32_t b_crossed = 0;
  double b_cross_time = 0, b_cross_depth = 0;
  std::vector<ProtocolEvent> events;
  ProtocolEvent open_event;
  std::vector<double> sample_t, sample_v;
};

void write_checkpoint(const std::filesystem::path& path, const Checkpoint& c);
Checkpoint read_checkpoint(const std::filesystem::path& path);

}  // namespace shields::io
