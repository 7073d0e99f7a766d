// The CSV trajectory-frame reader (frames/frame_*.csv, read by render).
#include <cstdint>

#include "fuzz_support.hpp"
#include "shields/base/error.hpp"
#include "shields/trajectory/frame_csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = shields::fuzz::write_scratch("frame.csv", data, size);
  try {
    shields::trajectory::read_frame_csv(path);
  } catch (const shields::Error&) {
  }
  return 0;
}
