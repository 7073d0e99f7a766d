// The VTK .vtp frame reader (trajectory/frame_<step>.vtp, read by read_trajectory): every frame it
// returns passes check_read_frame (trajectory/frame.hpp), the same checks as the other readers.
#include <cstdint>

#include "fuzz_support.hpp"
#include "shields/base/error.hpp"
#include "shields/trajectory/vtk_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = shields::fuzz::write_scratch("frame_000000000.vtp", data, size);
  try {
    shields::trajectory::read_vtp(path);
  } catch (const shields::Error&) {
  }
  return 0;
}
