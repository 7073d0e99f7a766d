#include "shields/base/durable_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include "shields/base/error.hpp"

namespace shields {

namespace fs = std::filesystem;

void throw_io_failure(const fs::path& path, std::string_view action, int err) {
  const char* why = (err == ENOSPC || err == EDQUOT) ? " (disk full)"
                    : err == EROFS                   ? " (read-only file system)"
                                                     : "";
  throw IoError(fmt::format("'{}': cannot {}: {}{}", path.string(), action, std::strerror(err), why));
}

void check_output_path(const fs::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return;  // absent (or unreachable: the write will say)
  if (S_ISREG(st.st_mode)) return;
  if (S_ISDIR(st.st_mode))
    throw IoError(fmt::format("'{}' is a directory where a file belongs: refusing to replace it",
                              path.string()));
  const char* kind = S_ISCHR(st.st_mode)    ? "a character device"
                     : S_ISBLK(st.st_mode)  ? "a block device"
                     : S_ISFIFO(st.st_mode) ? "a fifo"
                     : S_ISSOCK(st.st_mode) ? "a socket"
                                            : "not a regular file";
  throw Error(fmt::format("'{}' is {}, not a regular file: output is written only to regular "
                          "files (refusing to replace or write through it)",
                          path.string(), kind));
}

namespace {

// The descriptor of `path` opened as InputFile opens it, or -1 with `why` said.
int open_regular(const fs::path& path, std::uint64_t max_bytes, std::string_view what,
                 std::uint64_t& size, std::string& why) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) {
    why = std::strerror(errno);
    return -1;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    why = std::strerror(errno);
    ::close(fd);
    return -1;
  }
  if (!S_ISREG(st.st_mode)) {
    const char* kind = S_ISDIR(st.st_mode)    ? "a directory"
                       : S_ISFIFO(st.st_mode) ? "a fifo"
                       : S_ISCHR(st.st_mode)  ? "a character device"
                       : S_ISBLK(st.st_mode)  ? "a block device"
                       : S_ISSOCK(st.st_mode) ? "a socket"
                                              : "not a regular file";
    why = fmt::format("it is {}, not a regular file", kind);
    ::close(fd);
    return -1;
  }
  size = static_cast<std::uint64_t>(st.st_size);
  if (size > max_bytes) {
    why = fmt::format("it holds {} bytes, more than the {} a {} may hold", size, max_bytes, what);
    ::close(fd);
    return -1;
  }
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags >= 0) ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  return fd;
}

}  // namespace

InputFile::InputFile(const fs::path& path, std::string_view what, std::uint64_t max_bytes)
    : path_(path), what_(what) {
  std::string why;
  fd_ = open_regular(path, max_bytes, what, size_, why);
  if (fd_ < 0) throw Error(fmt::format("cannot read {} '{}': {}", what_, path_.string(), why));
}

std::string input_file_refusal(const fs::path& path) {
  std::uint64_t size = 0;
  std::string why;
  const int fd = open_regular(path, unbounded_input, "file", size, why);
  if (fd >= 0) ::close(fd);
  return why;
}

InputFile::~InputFile() {
  if (fd_ >= 0) ::close(fd_);
}

std::string InputFile::read_all() {
  std::string out;
  out.reserve(static_cast<std::size_t>(size_));
  char buf[1 << 16];
  while (true) {
    const ssize_t n = ::read(fd_, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw Error(fmt::format("cannot read {} '{}': {}", what_, path_.string(),
                              std::strerror(errno)));
    }
    if (n == 0) break;
    out.append(buf, static_cast<std::size_t>(n));
  }
  return out;
}

void check_input_file(const fs::path& path, std::string_view what, std::uint64_t max_bytes) {
  InputFile file(path, what, max_bytes);
}

std::string read_input_file(const fs::path& path, std::string_view what, std::uint64_t max_bytes) {
  InputFile file(path, what, max_bytes);
  return file.read_all();
}

void sync_directory(const fs::path& dir) {
  const fs::path d = dir.empty() ? fs::path(".") : dir;
  const int fd = ::open(d.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw_io_failure(d, "open the directory to sync it", errno);
  // Some file systems cannot fsync a directory (EINVAL): their renames are as durable as they get.
  if (::fsync(fd) != 0 && errno != EINVAL && errno != EROFS) {
    const int err = errno;
    ::close(fd);
    throw_io_failure(d, "sync the directory", err);
  }
  ::close(fd);
}

void sync_file(std::FILE* file, const fs::path& path) {
  if (std::fflush(file) != 0) throw_io_failure(path, "write", errno);
  if (::fsync(::fileno(file)) != 0 && errno != EINVAL) throw_io_failure(path, "sync", errno);
}

void write_file_durably(const fs::path& path, std::initializer_list<std::string_view> parts) {
  check_output_path(path);
  fs::path tmp = path;
  tmp += ".tmp";
  check_output_path(tmp);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw_io_failure(path, "create its temporary file " + tmp.filename().string(), errno);
  auto fail = [&](std::string_view action, int err) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw_io_failure(path, action, err);
  };
  for (std::string_view part : parts) {
    const char* p = part.data();
    std::size_t left = part.size();
    while (left > 0) {
      const ssize_t n = ::write(fd, p, left);
      if (n < 0) {
        if (errno == EINTR) continue;
        fail("write", errno);
      }
      p += n;
      left -= static_cast<std::size_t>(n);
    }
  }
  if (::fsync(fd) != 0 && errno != EINVAL) fail("sync", errno);
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw_io_failure(path, "write", err);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw_io_failure(path, "replace", err);
  }
  sync_directory(path.parent_path());
}

}  // namespace shields
