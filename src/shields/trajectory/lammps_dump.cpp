#include "shields/trajectory/lammps_dump.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <optional>
#include <string>

#include "shields/model/error.hpp"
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
      : path_(path), in_(path, std::ios::binary) {
    if (!in_) detail::fail_file(path, "cannot open for reading");
  }
  bool next(std::string& line) {
    if (!std::getline(in_, line)) return false;
    offset_ += line.size() + 1;
    ++line_number_;
    return true;
  }
  std::uintmax_t offset() const { return offset_; }
  [[noreturn]] void fail(const std::string& message) const {
    detail::fail_file(path_, fmt::format("line {}: {}", line_number_, message));
  }

 private:
  std::filesystem::path path_;
  std::ifstream in_;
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

}  // namespace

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
