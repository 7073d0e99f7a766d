#pragma once
// Durable whole-file writes, the way SQLite commits (README "Failure behaviour"): the content goes
// to PATH.tmp, is flushed and fsynced, renamed over PATH, and the directory is fsynced; so PATH is
// either its old content or the whole new content, after a crash or a full disk at any moment.
// The lowest layer of the library holds it (every writer above uses it).
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <string_view>

namespace shields {

// Refuses an output path that exists and is not a regular file: a device, fifo or socket is bad
// input (shields::Error, status 2), a directory where a file belongs an I/O failure (IoError,
// status 5). Writers never replace nor write through such a path.
void check_output_path(const std::filesystem::path& path);

// The one way every reader opens a path (README "Failure behaviour"): regular files only. The
// path is opened with O_NONBLOCK, so a fifo cannot block the open (nor a signal wait behind it),
// the descriptor's own fstat must say a regular file (a fifo, device, socket or directory is
// refused before one byte is read), then the descriptor blocks again. With `max_bytes`, a larger
// file is refused (a format with a bound on its size). Throws shields::Error "cannot read WHAT
// 'PATH': ..." (a missing file, a symlink loop, no permission, not a regular file, too large).
inline constexpr std::uint64_t unbounded_input = ~std::uint64_t{0};
class InputFile {
 public:
  InputFile(const std::filesystem::path& path, std::string_view what,
            std::uint64_t max_bytes = unbounded_input);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;
  int fd() const { return fd_; }
  std::uint64_t size() const { return size_; }
  // The whole content (read with read(2), EINTR retried). Throws shields::Error on a read error.
  std::string read_all();

 private:
  std::filesystem::path path_;
  std::string what_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

// InputFile's checks, the file then closed: "" for a regular file that opens, else why not ("it
// is a fifo, not a regular file", "No such file or directory").
std::string input_file_refusal(const std::filesystem::path& path);

// InputFile's checks, the file then closed: for readers that open the path themselves afterwards
// (std::ifstream, libhdf5, SQLite).
void check_input_file(const std::filesystem::path& path, std::string_view what,
                      std::uint64_t max_bytes = unbounded_input);

// The whole of a file opened as InputFile opens it.
std::string read_input_file(const std::filesystem::path& path, std::string_view what,
                            std::uint64_t max_bytes = unbounded_input);

// Writes the concatenation of `parts` as the whole of `path`, durably (above). Throws IoError
// naming the file and the reason (disk full, permission) and leaves no PATH.tmp behind; PATH
// keeps what it held before.
void write_file_durably(const std::filesystem::path& path,
                        std::initializer_list<std::string_view> parts);
inline void write_file_durably(const std::filesystem::path& path, std::string_view content) {
  write_file_durably(path, {content});
}

// fsync of a directory, so that a rename or a new file in it survives a crash. Throws IoError.
void sync_directory(const std::filesystem::path& dir);

// fflush and fsync of an open file. Throws IoError naming `path`.
void sync_file(std::FILE* file, const std::filesystem::path& path);

// Throws IoError "PATH: cannot ACTION: strerror(err)", with "(disk full)" for ENOSPC/EDQUOT and
// "(read-only file system)" for EROFS.
[[noreturn]] void throw_io_failure(const std::filesystem::path& path, std::string_view action,
                                   int err);

}  // namespace shields
