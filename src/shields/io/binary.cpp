#include "shields/io/binary.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

#include <fmt/format.h>

#include "shields/base/error.hpp"
#include "shields/base/durable_file.hpp"

namespace shields::io {

std::uint64_t fnv1a64(const void* data, std::size_t size, std::uint64_t h) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ull;
  }
  return h;
}

std::optional<std::uint64_t> fnv1a64_file(const std::filesystem::path& path, std::uint64_t from,
                                          std::uint64_t to, std::uint64_t h) {
  try {
    InputFile file(path, "file");
    if (file.size() < to) return std::nullopt;
    std::vector<char> buf(1 << 16);
    std::uint64_t at = from;
    while (at < to) {
      const auto want = static_cast<std::size_t>(std::min<std::uint64_t>(to - at, buf.size()));
      const ssize_t n = ::pread(file.fd(), buf.data(), want, static_cast<off_t>(at));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return std::nullopt;
      h = fnv1a64(buf.data(), static_cast<std::size_t>(n), h);
      at += static_cast<std::uint64_t>(n);
    }
    return h;
  } catch (const Error&) {
    return std::nullopt;
  }
}

// Refuses to resume onto an appended file that is not what the run wrote up to the checkpoint:
// shorter, missing, or with other bytes in its checkpointed prefix (another writer, an edit).
void check_file_prefix(const std::filesystem::path& p, std::uint64_t bytes, std::uint64_t checksum) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(p, ec);
  if (ec)
    throw Error(fmt::format("cannot resume: '{}' is missing or unreadable, but the checkpoint "
                            "recorded {} bytes of it",
                            p.string(), bytes));
  if (size < bytes)
    throw Error(fmt::format("cannot resume: '{}' holds {} bytes, fewer than the {} the checkpoint "
                            "recorded (truncated after the checkpoint?)",
                            p.string(), size, bytes));
  check_input_file(p, "file");  // regular files only, opened without blocking
  const std::optional<std::uint64_t> h = io::fnv1a64_file(p, 0, bytes);
  if (!h || *h != checksum)
    throw Error(fmt::format("cannot resume: the first {} bytes of '{}' are not what the run wrote "
                            "before its checkpoint (checksum differs): the file was changed",
                            bytes, p.string()));
}

void BinaryWriter::write_file(const std::filesystem::path& path, const char magic[8],
                              std::uint32_t version) const {
  const std::uint64_t size = buf_.size(), sum = fnv1a64(buf_.data(), buf_.size());
  auto bytes = [](const auto& v) {
    return std::string_view(reinterpret_cast<const char*>(&v), sizeof v);
  };
  write_file_durably(path, {std::string_view(magic, 8), bytes(version), bytes(size),
                            std::string_view(buf_.data(), buf_.size()), bytes(sum)});
}

BinaryReader::BinaryReader(const std::filesystem::path& path, const char magic[8],
                           std::uint32_t version)
    : path_(path) {
  const std::string all = read_input_file(path, "checkpoint");
  const std::size_t header = 8 + sizeof(std::uint32_t) + sizeof(std::uint64_t);
  if (all.size() < header + sizeof(std::uint64_t) || std::memcmp(all.data(), magic, 8) != 0)
    fail("not a shields file of this kind (bad magic or too short)");
  std::uint32_t file_version;
  std::memcpy(&file_version, all.data() + 8, sizeof file_version);
  if (file_version != version)
    fail(fmt::format("format version {} is not the supported version {}", file_version, version));
  std::uint64_t size;
  std::memcpy(&size, all.data() + 12, sizeof size);
  if (size != all.size() - header - sizeof(std::uint64_t))
    fail(fmt::format("truncated or padded: payload should be {} bytes, file holds {}", size,
                     all.size() - header - sizeof(std::uint64_t)));
  std::uint64_t sum;
  std::memcpy(&sum, all.data() + header + size, sizeof sum);
  if (sum != fnv1a64(all.data() + header, size)) fail("checksum mismatch (corrupted)");
  buf_.assign(all.begin() + static_cast<std::ptrdiff_t>(header),
              all.begin() + static_cast<std::ptrdiff_t>(header + size));
}

void BinaryReader::fail(const std::string& why) const {
  throw Error(fmt::format("'{}' is unusable: {}", path_.string(), why));
}

}  // namespace shields::io
