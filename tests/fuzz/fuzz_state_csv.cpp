// The CSV start-state importer (run.start_from = a .csv) and the checks run applies to it.
#include <cstdint>

#include "fuzz_support.hpp"
#include "shields/io/state_file.hpp"
#include "shields/model/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = shields::fuzz::write_scratch("state.csv", data, size);
  try {
    shields::io::LoadedState s = shields::io::read_state_csv(path, 1.4);
    if (s.state.width <= 0) s.state.width = 20.0;
    shields::io::check_start_state(s, 1.4);
  } catch (const shields::Error&) {
  }
  return 0;
}
