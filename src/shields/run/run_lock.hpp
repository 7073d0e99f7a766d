#pragma once
// The exclusive lock of a run directory: every process that writes one (shields run, --resume,
// render into it, a sweep's worker, which is a shields run) holds an flock on DIR/.shields.lock
// for its whole life; a second one is refused with the holder's pid. The kernel releases the lock
// when the holder dies, however it dies.
#include <filesystem>
#include <string>

namespace shields {

inline constexpr const char* run_lock_file = ".shields.lock";

class RunDirLock {
 public:
  // Locks `dir` (which must exist) for `holder` ("shields run", ...). Throws shields::Error
  // naming the holder's pid if another process holds it, IoError if the directory is not
  // writable.
  RunDirLock(const std::filesystem::path& dir, const std::string& holder);
  ~RunDirLock();
  RunDirLock(const RunDirLock&) = delete;
  RunDirLock& operator=(const RunDirLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace shields
