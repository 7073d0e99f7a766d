#pragma once
// Internal helpers shared by the text readers and writers of this folder: a line reader that
// knows its file name and line number (so every parse error can name both), field splitting,
// strict number parsing (whole-file writes: durable_file.hpp).
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace shields::trajectory::detail {

class LineReader {
 public:
  explicit LineReader(const std::filesystem::path& path);

  // Reads the next line (without its end-of-line, '\r' removed); false at the end of the file.
  bool next(std::string& line);
  int line_number() const { return line_number_; }
  const std::filesystem::path& path() const { return path_; }

  // Throws shields::Error "PATH:LINE: message".
  [[noreturn]] void fail(const std::string& message) const;

 private:
  std::filesystem::path path_;
  std::ifstream in_;
  int line_number_ = 0;
};

std::string_view trim(std::string_view text);
// The text before a '#' (LAMMPS-style trailing comment), trimmed.
std::string_view strip_comment(std::string_view text);
std::vector<std::string_view> split_whitespace(std::string_view text);
std::vector<std::string_view> split_commas(std::string_view text);  // fields trimmed

// The value of attribute `name` of a one-line XML element (the VTK files of vtk_writer.hpp), or
// "" when absent.
std::string xml_attribute(const std::string& element, const std::string& name);

// Whole-field, finite numbers only ("1e3" yes, "1e3x", "", "nan", "inf" no).
std::optional<double> parse_double(std::string_view text);
std::optional<std::int64_t> parse_int(std::string_view text);

// Parse or fail with the reader's file and line, naming the field.
double require_double(const LineReader& reader, std::string_view text, std::string_view what);
std::int64_t require_int(const LineReader& reader, std::string_view text, std::string_view what);

// Full precision: %.17g, enough to read back the identical double.
std::string format_double(double value);

// A resume's check of a trajectory against its checkpoint, before anything is cut: throws
// shields::Error unless `kept` (the frames with step <= after_step) is `expected` (none: no check).
void check_frames_kept(const std::filesystem::path& path, std::size_t kept,
                       std::optional<std::size_t> expected, std::int64_t after_step);

// Throws shields::Error "PATH: message".
[[noreturn]] void fail_file(const std::filesystem::path& path, const std::string& message);

// Wraps x into [0, width); values already inside are returned unchanged (bit for bit).
double wrap_periodic(double x, double width);

}  // namespace shields::trajectory::detail
