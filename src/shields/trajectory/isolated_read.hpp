#pragma once
// Internal: the first reading of an HDF5 file is done in a child process with bounded memory and
// time, so that a corrupt file on which libhdf5 itself loops or allocates without bound (seen with
// libhdf5 1.10 on fuzzed files: a cycle in a group's B-tree makes H5Lexists allocate until the
// machine runs out of memory) ends as a shields::Error naming the file instead of hanging or
// exhausting the machine. The parent repeats the read only after the child finished it within the
// bounds; libhdf5 is deterministic on the same bytes, so the repetition is bounded too.
#include <filesystem>
#include <functional>

namespace shields::trajectory::detail {

struct IsolationLimits {
#ifndef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
  double seconds = 60.0;                  // wall-clock limit of the child
  double extra_bytes = 1.0 * (1u << 30);  // memory the child may use beyond the parent's, plus...
#else
  // Fuzz builds (make fuzz): a fuzzer's mutations of a file that exhausts the limit do the same;
  // under the sanitizers, a GiB of libhdf5's small allocations takes a minute per input.
  double seconds = 20.0;
  double extra_bytes = 128.0 * (1u << 20);
#endif
  double bytes_per_file_byte = 4.0;  // ... this many times the file's size
};

// Runs `probe` in a forked child under the limits. Returns when the child finished the probe;
// throws shields::Error carrying the child's message when the probe threw one, and a
// shields::Error naming `path` when the child exceeded a limit or died. Where fork is not
// available the probe simply runs in this process.
void isolated_read(const std::filesystem::path& path, const std::function<void()>& probe,
                   const IsolationLimits& limits = {});

}  // namespace shields::trajectory::detail
