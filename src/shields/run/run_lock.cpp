#include "shields/run/run_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "shields/base/error.hpp"

namespace shields {

RunDirLock::RunDirLock(const std::filesystem::path& dir, const std::string& holder) {
  // Up front, not at the first checkpoint or the end of the run.
  if (::access(dir.c_str(), W_OK) != 0)
    throw IoError(fmt::format("cannot write in '{}': {}", dir.string(), std::strerror(errno)));
  const auto path = dir / run_lock_file;
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0)
    throw IoError(fmt::format("cannot create the lock file '{}': {}", path.string(),
                              std::strerror(errno)));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    std::ifstream in(path);
    std::string who((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    while (!who.empty() && (who.back() == '\n' || who.back() == ' ')) who.pop_back();
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK)
      throw Error(fmt::format("run directory '{}' is in use by {}: one process writes a run "
                              "directory at a time",
                              dir.string(), who.empty() ? "another process" : who));
    throw IoError(fmt::format("cannot lock '{}': {}", path.string(), std::strerror(err)));
  }
  const std::string text = fmt::format("process {} ({})\n", ::getpid(), holder);
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, text.data(), text.size(), 0) < 0) {
    // The lock holds without the text; only the refusal message of a second process loses the pid.
  }
}

RunDirLock::~RunDirLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the flock
}

}  // namespace shields
