// The LAMMPS data importer (run.start_from = a .data file) and the checks run applies to it.
#include <cstdint>

#include "fuzz_support.hpp"
#include "shields/io/state_file.hpp"
#include "shields/base/error.hpp"
#include "shields/model/params.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = shields::fuzz::write_scratch("state.data", data, size);
  // The model's size ratio (the default of system.size_ratio), as `shields run` reads it.
  static const double ratio = shields::ParamSet().real("system.size_ratio");
  try {
    shields::io::LoadedState s = shields::io::read_lammps_state(path, ratio);
    shields::io::check_start_state(s, ratio);
  } catch (const shields::Error&) {
  }
  return 0;
}
