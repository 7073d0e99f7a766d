// The H5MD trajectory reader (trajectory.h5, read by render and by --resume's append).
#include <cstdint>

#include "fuzz_support.hpp"
#include "shields/base/error.hpp"
#include "shields/trajectory/h5md.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = shields::fuzz::write_scratch("trajectory.h5", data, size);
  try {
    const std::size_t n = shields::trajectory::h5md_frame_count(path);
    if (n > 0) shields::trajectory::read_h5md_frame(path, n - 1);
  } catch (const shields::Error&) {
  }
  return 0;
}
