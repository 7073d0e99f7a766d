#pragma once
// Durable whole-file writes, the way SQLite commits (README "Failure behaviour"): the content goes
// to PATH.tmp, is flushed and fsynced, renamed over PATH, and the directory is fsynced; so PATH is
// either its old content or the whole new content, after a crash or a full disk at any moment.
// The lowest layer of the library holds it (every writer above uses it).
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

// Refuses an input path that is not a regular file before anything opens it (a fifo would block
// the open, a directory read as empty): shields::Error "cannot read WHAT 'PATH': ...".
void check_input_file(const std::filesystem::path& path, std::string_view what);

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
