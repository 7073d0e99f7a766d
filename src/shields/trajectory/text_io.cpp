#include "shields/trajectory/text_io.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <system_error>

#include "shields/base/error.hpp"
#include "shields/base/durable_file.hpp"

namespace shields::trajectory::detail {

LineReader::LineReader(const std::filesystem::path& path) : path_(path) {
  // Regular files only, opened without blocking (durable_file.hpp, InputFile).
  if (const std::string why = input_file_refusal(path); !why.empty())
    fail_file(path, "cannot open for reading: " + why);
  in_.open(path);
  if (!in_) fail_file(path, "cannot open for reading");
}

bool LineReader::next(std::string& line) {
  if (!std::getline(in_, line)) return false;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  ++line_number_;
  return true;
}

void LineReader::fail(const std::string& message) const {
  throw Error(fmt::format("{}:{}: {}", path_.string(), line_number_, message));
}

void fail_file(const std::filesystem::path& path, const std::string& message) {
  throw Error(fmt::format("{}: {}", path.string(), message));
}

void check_frames_kept(const std::filesystem::path& path, std::size_t kept,
                       std::optional<std::size_t> expected, std::int64_t after_step) {
  if (!expected || kept == *expected) return;
  fail_file(path, fmt::format("cannot resume: it holds {} complete frames up to step {}, the "
                              "checkpoint recorded {} (the trajectory was truncated or changed "
                              "after the checkpoint)",
                              kept, after_step, *expected));
}

std::string_view trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t\r\n");
  return text.substr(first, last - first + 1);
}

std::string_view strip_comment(std::string_view text) {
  return trim(text.substr(0, text.find('#')));
}

std::vector<std::string_view> split_whitespace(std::string_view text) {
  std::vector<std::string_view> fields;
  std::size_t pos = 0;
  while (true) {
    pos = text.find_first_not_of(" \t", pos);
    if (pos == std::string_view::npos) break;
    const auto end = text.find_first_of(" \t", pos);
    fields.push_back(text.substr(pos, end == std::string_view::npos ? end : end - pos));
    if (end == std::string_view::npos) break;
    pos = end;
  }
  return fields;
}

std::vector<std::string_view> split_commas(std::string_view text) {
  std::vector<std::string_view> fields;
  std::size_t pos = 0;
  while (true) {
    const auto end = text.find(',', pos);
    fields.push_back(trim(text.substr(pos, end == std::string_view::npos ? end : end - pos)));
    if (end == std::string_view::npos) break;
    pos = end + 1;
  }
  return fields;
}

std::optional<double> parse_double(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc{} || end != text.data() + text.size()) return std::nullopt;
  if (!std::isfinite(value)) return std::nullopt;
  return value;
}

std::optional<std::int64_t> parse_int(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  std::int64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc{} || end != text.data() + text.size()) return std::nullopt;
  return value;
}

double require_double(const LineReader& reader, std::string_view text, std::string_view what) {
  const auto value = parse_double(text);
  if (!value) reader.fail(fmt::format("{} '{}' is not a finite number", what, text));
  return *value;
}

std::int64_t require_int(const LineReader& reader, std::string_view text, std::string_view what) {
  const auto value = parse_int(text);
  if (!value) reader.fail(fmt::format("{} '{}' is not an integer", what, text));
  return *value;
}

std::string xml_attribute(const std::string& element, const std::string& name) {
  const auto key = " " + name + "=\"";
  const auto start = element.find(key);
  if (start == std::string::npos) return {};
  const auto begin = start + key.size();
  const auto end = element.find('"', begin);
  return end == std::string::npos ? std::string() : element.substr(begin, end - begin);
}

std::string format_double(double value) {
  return fmt::format("{:.17g}", value);
}

double wrap_periodic(double x, double width) {
  if (x >= 0.0 && x < width) return x;
  double wrapped = x - width * std::floor(x / width);
  if (wrapped >= width) wrapped = 0.0;  // rounding of a tiny negative x
  return wrapped;
}

}  // namespace shields::trajectory::detail
