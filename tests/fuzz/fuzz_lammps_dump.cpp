// The LAMMPS dump reader (trajectory.dump, read by read_trajectory and scanned by --resume's
// append): frame count, the first and the last frame, each checked by check_read_frame.
#include <cstdint>

#include "fuzz_support.hpp"
#include "shields/base/error.hpp"
#include "shields/trajectory/lammps_dump.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = shields::fuzz::write_scratch("trajectory.dump", data, size);
  try {
    const std::size_t n = shields::trajectory::lammps_dump_frame_count(path);
    if (n > 0) shields::trajectory::read_lammps_dump_frame(path, 0);
    if (n > 1) shields::trajectory::read_lammps_dump_frame(path, n - 1);
  } catch (const shields::Error&) {
  }
  return 0;
}
