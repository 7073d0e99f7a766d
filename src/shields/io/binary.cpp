#include "shields/io/binary.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

#include <fmt/format.h>

#include "shields/model/error.hpp"
#include "shields/trajectory/durable_file.hpp"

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
  check_input_file(path, "checkpoint");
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
