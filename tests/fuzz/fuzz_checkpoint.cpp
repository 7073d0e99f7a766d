// The checkpoint reader, as --resume uses it. The input is the payload: the target wraps it in a
// valid header and checksum, so the fuzzer explores the sections rather than the checksum; an
// input that starts with the magic is read as a whole file, header and checksum included.
#include <cstdint>
#include <cstring>
#include <vector>

#include "fuzz_support.hpp"
#include "shields/io/binary.hpp"
#include "shields/io/checkpoint.hpp"
#include "shields/base/error.hpp"
#include "shields/model/model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const char magic[8] = {'S', 'H', 'L', 'D', 'C', 'K', 'P', 'T'};
  std::vector<std::uint8_t> file(magic, magic + 8);
  const std::uint32_t version = shields::io::checkpoint_version;
  const std::uint64_t length = size, sum = shields::io::fnv1a64(data, size);
  auto append = [&](const void* p, std::size_t n) {
    if (n == 0) return;
    const std::size_t at = file.size();
    file.resize(at + n);
    std::memcpy(file.data() + at, p, n);
  };
  append(&version, sizeof version);
  append(&length, sizeof length);
  append(data, size);
  append(&sum, sizeof sum);
  const bool raw = size >= 8 && std::memcmp(data, magic, 8) == 0;
  const auto path = raw ? shields::fuzz::write_scratch("checkpoint.bin", data, size)
                        : shields::fuzz::write_scratch("checkpoint.bin", file.data(), file.size());
  try {
    const shields::io::Checkpoint c = shields::io::read_checkpoint(path);
    const auto params =
        shields::ParamSet::from_toml_string(shields::io::get_run(c).config_toml, "checkpoint config");
    shields::io::get_state(c);
    shields::Model::from_params(params);
  } catch (const shields::Error&) {
  }
  return 0;
}
