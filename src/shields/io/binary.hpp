#pragma once
// Checksummed binary files (checkpoints): magic, format version, payload length, payload, FNV-1a 64
// checksum of the payload. Written to a temporary file and renamed, so a crash never leaves a
// half-written checkpoint in place of a good one.
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

namespace shields::io {

inline constexpr std::uint64_t fnv1a64_basis = 0xcbf29ce484222325ull;
// FNV-1a of `size` bytes, continuing from `h` (the hash of what came before; the basis for none).
std::uint64_t fnv1a64(const void* data, std::size_t size, std::uint64_t h = fnv1a64_basis);
// FNV-1a of the bytes [from, to) of a file, continuing from `h`; nullopt when the file cannot be
// read or holds fewer than `to` bytes. Opened as every reader opens (durable_file.hpp: InputFile).
std::optional<std::uint64_t> fnv1a64_file(const std::filesystem::path& path, std::uint64_t from,
                                          std::uint64_t to, std::uint64_t h = fnv1a64_basis);

// A resume's check of a file the run wrote before its checkpoint (README "Failure behaviour"):
// throws shields::Error naming it unless it exists, holds at least `bytes` bytes and those have
// the checkpointed checksum (not shorter, not missing, not changed).
void check_file_prefix(const std::filesystem::path& path, std::uint64_t bytes,
                       std::uint64_t checksum);

class BinaryWriter {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    append(&v, sizeof(T));
  }
  template <class T>
  void put_vector(const std::vector<T>& v) {
    put<std::uint64_t>(v.size());
    append(v.data(), v.size() * sizeof(T));
  }
  void put_string(const std::string& s) {
    put<std::uint64_t>(s.size());
    append(s.data(), s.size());
  }
  // Durable and atomic: base/durable_file.hpp.
  void write_file(const std::filesystem::path& path, const char magic[8],
                  std::uint32_t version) const;

 private:
  void append(const void* p, std::size_t n) {
    if (n == 0) return;
    const std::size_t old = buf_.size();
    buf_.resize(old + n);
    std::memcpy(buf_.data() + old, p, n);
  }
  std::vector<char> buf_;
};

class BinaryReader {
 public:
  // Verifies magic, version, length and checksum; throws shields::Error naming the file otherwise.
  BinaryReader(const std::filesystem::path& path, const char magic[8], std::uint32_t version);

  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    need(sizeof(T));
    T v;
    std::memcpy(&v, buf_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  template <class T>
  std::vector<T> get_vector() {
    const auto n = get<std::uint64_t>();
    if (n > (buf_.size() - pos_) / sizeof(T)) fail("vector length beyond the end of the file");
    std::vector<T> v(n);
    std::memcpy(v.data(), buf_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
    return v;
  }
  std::string get_string() {
    const auto n = get<std::uint64_t>();
    need(n);
    std::string s(buf_.data() + pos_, n);
    pos_ += n;
    return s;
  }
  bool at_end() const { return pos_ == buf_.size(); }

 private:
  void need(std::size_t n) {
    if (n > buf_.size() - pos_) fail("record beyond the end of the payload");
  }
  [[noreturn]] void fail(const std::string& why) const;
  std::filesystem::path path_;
  std::vector<char> buf_;
  std::size_t pos_ = 0;
};

}  // namespace shields::io
