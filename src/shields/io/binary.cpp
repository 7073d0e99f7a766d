#include "shields/io/binary.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

#include <fmt/format.h>

#include "shields/model/error.hpp"

namespace shields::io {

std::uint64_t fnv1a64(const void* data, std::size_t size, std::uint64_t h) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ull;
  }
  return h;
}

void BinaryWriter::write_file(const std::filesystem::path& path, const char magic[8],
                              std::uint32_t version) const {
  const auto tmp = path.string() + ".tmp";
  std::error_code ec;
  {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) throw IoError(fmt::format("cannot write '{}': {}", tmp, std::strerror(errno)));
    const std::uint64_t size = buf_.size(), sum = fnv1a64(buf_.data(), buf_.size());
    bool ok = std::fwrite(magic, 1, 8, f) == 8 && std::fwrite(&version, sizeof version, 1, f) == 1 &&
              std::fwrite(&size, sizeof size, 1, f) == 1 &&
              std::fwrite(buf_.data(), 1, buf_.size(), f) == buf_.size() &&
              std::fwrite(&sum, sizeof sum, 1, f) == 1;
    ok = (std::fflush(f) == 0) && ok;
    ok = (std::fclose(f) == 0) && ok;
    if (!ok) {
      const int err = errno;
      std::filesystem::remove(tmp, ec);
      throw IoError(fmt::format("writing '{}' failed: {}", tmp, std::strerror(err)));
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw IoError(fmt::format("cannot replace '{}': {}", path.string(), ec.message()));
  }
}

BinaryReader::BinaryReader(const std::filesystem::path& path, const char magic[8],
                           std::uint32_t version)
    : path_(path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("cannot read '{}'", path.string()));
  std::vector<char> all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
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
