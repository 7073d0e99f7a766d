#include "shields/trajectory/lammps_dump.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "shields/base/error.hpp"
#include "shields/base/durable_file.hpp"
#include "shields/trajectory/lammps_data.hpp"
#include "shields/trajectory/text_io.hpp"

namespace shields::trajectory {

namespace {

std::string frame_header(const Frame& frame) {
  double y_low = 0.0;
  double y_high = 1.0;
  for (std::size_t i = 0; i < grain_count(frame); ++i) {
    y_low = std::min(y_low, frame.y[i] - 0.5 * frame.diameter[i]);
    y_high = std::max(y_high, frame.y[i] + 0.5 * frame.diameter[i]);
  }
  using detail::format_double;
  return fmt::format(
      "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS pp ff pp\n0 {}\n{} {}\n"
      "-0.5 0.5\nITEM: ATOMS id type x y z vx vy vz radius phi{}\n",
      frame.step, grain_count(frame), format_double(frame.width), format_double(y_low),
      format_double(y_high), has_spin(frame) ? " omegax omegay omegaz" : "");
}

std::string frame_rows(const Frame& frame) {
  using detail::format_double;
  const auto types = grain_types(frame);
  std::string out;
  for (std::size_t i = 0; i < grain_count(frame); ++i) {
    out += fmt::format("{} {} {} {} 0 {} {} 0 {} {}\n", frame.id[i] + 1, types[i],
                       format_double(frame.x[i]), format_double(frame.y[i]),
                       format_double(frame.vx[i]), format_double(frame.vy[i]),
                       format_double(0.5 * frame.diameter[i]), format_double(frame.phi[i]));
    if (has_spin(frame)) {
      out.pop_back();
      out += " 0 0 " + format_double(frame.omega[i]) + "\n";
    }
  }
  return out;
}

// Reads a dump line by line, knowing the byte offset just past the last line read.
class DumpScanner {
 public:
  explicit DumpScanner(const std::filesystem::path& path)
      : path_(path) {
    size_ = InputFile(path, "LAMMPS dump").size();  // regular files only, without blocking
    in_.open(path, std::ios::binary);
    if (!in_) detail::fail_file(path, "cannot open for reading");
  }
  bool next(std::string& line) {
    if (!std::getline(in_, line)) return false;
    offset_ += line.size() + 1;
    ++line_number_;
    return true;
  }
  std::uintmax_t offset() const { return offset_; }
  const std::filesystem::path& path() const { return path_; }
  // A NUMBER OF ATOMS the file cannot hold (an atom row is at least 20 bytes: ten fields) is
  // refused before anything is read or allocated for it.
  void check_atoms(std::int64_t atoms) const {
    if (static_cast<double>(atoms) * 20.0 > static_cast<double>(size_))
      fail(fmt::format("NUMBER OF ATOMS {} is more than the file's {} bytes can hold (an atom row "
                       "is at least 20 bytes)",
                       atoms, size_));
  }
  [[noreturn]] void fail(const std::string& message) const {
    detail::fail_file(path_, fmt::format("line {}: {}", line_number_, message));
  }

 private:
  std::filesystem::path path_;
  std::ifstream in_;
  std::uint64_t size_ = 0;
  std::uintmax_t offset_ = 0;
  int line_number_ = 0;
};

// Reads one frame after its "ITEM: TIMESTEP" line; false if the file ends inside it.
bool skip_frame(DumpScanner& scanner, std::int64_t& step) {
  std::string line;
  if (!scanner.next(line)) return false;
  const auto parsed_step = detail::parse_int(detail::trim(line));
  if (!parsed_step) scanner.fail("TIMESTEP value is not an integer");
  step = *parsed_step;
  std::optional<std::int64_t> atoms;
  while (scanner.next(line)) {
    if (line == "ITEM: NUMBER OF ATOMS") {
      if (!scanner.next(line)) return false;
      atoms = detail::parse_int(detail::trim(line));
      if (!atoms || *atoms < 0) scanner.fail("NUMBER OF ATOMS is not a count");
      scanner.check_atoms(*atoms);
    } else if (line.rfind("ITEM: ATOMS", 0) == 0) {
      if (!atoms) scanner.fail("ITEM: ATOMS before ITEM: NUMBER OF ATOMS");
      for (std::int64_t row = 0; row < *atoms; ++row) {
        if (!scanner.next(line)) return false;
      }
      return true;
    }
  }
  return false;
}

// Where to cut the file: just past the last complete frame with TIMESTEP <= after_step.
struct Cut {
  std::uintmax_t offset = 0;
  std::size_t frames = 0;
};

Cut find_cut(const std::filesystem::path& path, std::int64_t after_step) {
  DumpScanner scanner(path);
  Cut cut;
  std::string line;
  while (scanner.next(line)) {
    if (line != "ITEM: TIMESTEP") scanner.fail("expected 'ITEM: TIMESTEP' at the start of a frame");
    std::int64_t step = 0;
    if (!skip_frame(scanner, step) || step > after_step) break;
    cut.offset = scanner.offset();
    cut.frames += 1;
  }
  cut.offset = std::min(cut.offset, std::filesystem::file_size(path));
  return cut;
}

// The next line, or a failure naming what the frame lacks.
std::string expect_line(DumpScanner& scanner, const char* what) {
  std::string line;
  if (!scanner.next(line)) scanner.fail(fmt::format("the file ends before {}", what));
  return line;
}

void expect_item(DumpScanner& scanner, const std::string& item) {
  if (expect_line(scanner, item.c_str()) != item) scanner.fail(fmt::format("expected '{}'", item));
}

std::vector<double> numbers(DumpScanner& scanner, const std::string& line, std::size_t count,
                            const char* what) {
  const auto fields = detail::split_whitespace(line);
  if (fields.size() != count)
    scanner.fail(fmt::format("{}: {} fields, expected {}", what, fields.size(), count));
  std::vector<double> out;
  for (auto f : fields) {
    const auto v = detail::parse_double(f);
    if (!v) scanner.fail(fmt::format("{}: '{}' is not a finite number", what, f));
    out.push_back(*v);
  }
  return out;
}

// One frame, its "ITEM: TIMESTEP" line read, laid out as frame_header and frame_rows write it.
Frame parse_frame(DumpScanner& scanner) {
  const auto step = detail::parse_int(detail::trim(expect_line(scanner, "the TIMESTEP value")));
  if (!step) scanner.fail("TIMESTEP value is not an integer");
  expect_item(scanner, "ITEM: NUMBER OF ATOMS");
  const auto atoms = detail::parse_int(detail::trim(expect_line(scanner, "NUMBER OF ATOMS")));
  if (!atoms || *atoms <= 0) scanner.fail("NUMBER OF ATOMS is not a count of grains");
  scanner.check_atoms(*atoms);
  expect_item(scanner, "ITEM: BOX BOUNDS pp ff pp");
  const auto x_bounds = numbers(scanner, expect_line(scanner, "the x bounds"), 2, "x bounds");
  if (x_bounds[0] != 0 || !(x_bounds[1] > 0)) scanner.fail("x bounds: expected 0 W with W > 0");
  numbers(scanner, expect_line(scanner, "the y bounds"), 2, "y bounds");
  numbers(scanner, expect_line(scanner, "the z bounds"), 2, "z bounds");
  const std::string columns = expect_line(scanner, "ITEM: ATOMS");
  const std::string plain = "ITEM: ATOMS id type x y z vx vy vz radius phi";
  const bool spin = columns == plain + " omegax omegay omegaz";
  if (columns != plain && !spin)
    scanner.fail(fmt::format("expected '{}' (and omegax omegay omegaz)", plain));
  const auto n = static_cast<std::size_t>(*atoms);
  Frame f = make_frame(n, x_bounds[1]);
  f.step = *step;
  f.time = f.theta = std::numeric_limits<double>::quiet_NaN();  // not in a dump
  if (spin) f.omega.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto v = numbers(scanner, expect_line(scanner, "every grain's row"), spin ? 13 : 10, "atom row");
    if (v[0] < 1 || v[0] != std::floor(v[0]) || v[0] > static_cast<double>(max_frame_id) + 1)
      scanner.fail("atom row: id is not an integer from 1 to 2^53 + 1");
    f.id[i] = static_cast<std::int64_t>(v[0]) - 1;
    f.x[i] = v[2], f.y[i] = v[3], f.vx[i] = v[5], f.vy[i] = v[6];
    f.diameter[i] = 2 * v[8];  // frame_rows writes 0.5 D_i: exact both ways
    f.phi[i] = v[9];
    if (spin) f.omega[i] = v[12];
  }
  check_read_frame(f, scanner.path().string());
  return f;
}

}  // namespace

std::size_t lammps_dump_frame_count(const std::filesystem::path& path) {
  DumpScanner scanner(path);
  std::size_t frames = 0;
  std::string line;
  while (scanner.next(line)) {
    if (line != "ITEM: TIMESTEP") scanner.fail("expected 'ITEM: TIMESTEP' at the start of a frame");
    std::int64_t step = 0;
    if (!skip_frame(scanner, step)) {
      // A half-written last frame is not counted; a file without one complete frame says so.
      if (frames == 0)
        scanner.fail("the file ends inside its first frame: it holds no complete frame");
      break;
    }
    ++frames;
  }
  return frames;
}

Frame read_lammps_dump_frame(const std::filesystem::path& path, std::size_t index) {
  DumpScanner scanner(path);
  std::string line;
  for (std::size_t k = 0;; ++k) {
    if (!scanner.next(line))
      detail::fail_file(path, fmt::format("has {} complete frames: no frame {}", k, index));
    if (line != "ITEM: TIMESTEP") scanner.fail("expected 'ITEM: TIMESTEP' at the start of a frame");
    if (k == index) return parse_frame(scanner);
    std::int64_t step = 0;
    if (!skip_frame(scanner, step))
      detail::fail_file(path, fmt::format("has {} complete frames: no frame {}", k, index));
  }
}

void LammpsDumpWriter::open(const std::filesystem::path& path) {
  close();
  path_ = path;
  out_.open(path, std::ios::binary | std::ios::trunc);
  if (!out_) detail::fail_file(path, "cannot open for writing");
}

std::size_t LammpsDumpWriter::open_append(const std::filesystem::path& path,
                                          std::int64_t after_step,
                                          std::optional<std::size_t> expected) {
  close();
  const Cut cut = find_cut(path, after_step);
  detail::check_frames_kept(path, cut.frames, expected, after_step);
  std::filesystem::resize_file(path, cut.offset);
  path_ = path;
  out_.open(path, std::ios::binary | std::ios::app);
  if (!out_) detail::fail_file(path, "cannot open for appending");
  return cut.frames;
}

void LammpsDumpWriter::append(const Frame& frame) {
  if (!out_.is_open()) throw Error("LAMMPS dump: append() before open()");
  check_frame(frame, path_.string().c_str());
  out_ << frame_header(frame) << frame_rows(frame);
  out_.flush();
  if (!out_) throw IoError(path_.string() + ": write failed (disk full?)");
}

void LammpsDumpWriter::close() {
  if (out_.is_open()) out_.close();
}

}  // namespace shields::trajectory
