// The LAMMPS data importer (run.start_from = a .data file) and the checks run applies to it.
#include <cstdint>

#include "fuzz_support.hpp"
#include "shields/io/state_file.hpp"
#include "shields/model/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = shields::fuzz::write_scratch("state.data", data, size);
  try {
    shields::io::LoadedState s = shields::io::read_lammps_state(path, 1.4);
    shields::io::check_start_state(s, 1.4);
  } catch (const shields::Error&) {
  }
  return 0;
}
