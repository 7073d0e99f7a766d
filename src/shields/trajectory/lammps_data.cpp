#include "shields/trajectory/lammps_data.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <numbers>
#include <optional>
#include <unordered_map>

#include "shields/base/error.hpp"
#include "shields/base/durable_file.hpp"
#include "shields/trajectory/text_io.hpp"

namespace shields::trajectory {

using detail::LineReader;

namespace {

constexpr const char* kTitlePrefix = "LAMMPS data file written by shields:";
// Mass per area such that a disk of diameter D_s has the small-grain mass m_s = 1.
constexpr double kDiskDensity = 4.0 / std::numbers::pi;

std::string title_line(const Frame& frame) {
  return fmt::format("{} step {} time {} theta {}\n", kTitlePrefix, frame.step,
                     detail::format_double(frame.time), detail::format_double(frame.theta));
}

std::string header_block(const Frame& frame) {
  double y_low = 0.0;
  double y_high = 1.0;
  for (std::size_t i = 0; i < grain_count(frame); ++i) {
    y_low = std::min(y_low, frame.y[i] - 0.5 * frame.diameter[i]);
    y_high = std::max(y_high, frame.y[i] + 0.5 * frame.diameter[i] + 1.0);
  }
  using detail::format_double;
  return fmt::format("\n{} atoms\n2 atom types\n\n0 {} xlo xhi\n{} {} ylo yhi\n-0.5 0.5 zlo zhi\n",
                     grain_count(frame), format_double(frame.width), format_double(y_low),
                     format_double(y_high));
}

std::string atoms_section(const Frame& frame) {
  using detail::format_double;
  const auto types = grain_types(frame);
  std::string out = "\nAtoms # sphere\n\n";
  for (std::size_t i = 0; i < grain_count(frame); ++i) {
    out += fmt::format("{} {} {} {} {} {} 0\n", frame.id[i] + 1, types[i],
                       format_double(frame.diameter[i]), format_double(kDiskDensity),
                       format_double(frame.x[i]), format_double(frame.y[i]));
  }
  return out;
}

std::string velocities_section(const Frame& frame) {
  using detail::format_double;
  std::string out = "\nVelocities\n\n";
  for (std::size_t i = 0; i < grain_count(frame); ++i) {
    out += fmt::format("{} {} {} 0 0 0 0\n", frame.id[i] + 1, format_double(frame.vx[i]),
                       format_double(frame.vy[i]));
  }
  return out;
}

// Reads the file top to bottom; each member function handles one part of the format.
class DataReader {
 public:
  DataReader(const std::filesystem::path& path, std::vector<int>* atom_lines)
      : reader_(path), atom_lines_(atom_lines) {}
  Frame read();

 private:
  void read_title();
  std::optional<std::string> read_header();  // returns the first section keyword
  bool parse_header_line(std::string_view text);
  void require_header() const;
  std::optional<std::string> read_section(const std::string& keyword);
  // Reads `count` non-blank lines, calling `row` on the fields of each; returns the next keyword.
  template <class Row>
  std::optional<std::string> read_rows(const std::string& section, std::size_t count, Row row);
  std::optional<std::string> next_keyword();
  void parse_atom(const std::vector<std::string_view>& fields);
  void parse_velocity(const std::vector<std::string_view>& fields);

  LineReader reader_;
  std::vector<int>* atom_lines_ = nullptr;
  Frame frame_;
  std::optional<std::int64_t> atom_count_;
  std::optional<std::int64_t> type_count_;
  std::optional<double> x_low_;
  std::unordered_map<std::int64_t, std::size_t> index_of_id_;
  std::vector<bool> has_velocity_;
  bool has_atoms_ = false;
};

bool is_section_keyword(std::string_view text) {
  static constexpr std::string_view kKeywords[] = {
      "Atoms",     "Velocities",  "Masses",        "Ellipsoids",  "Lines",
      "Triangles", "Bodies",      "Bonds",         "Angles",      "Dihedrals",
      "Impropers", "Pair Coeffs", "PairIJ Coeffs", "Bond Coeffs", "Angle Coeffs"};
  for (auto keyword : kKeywords) {
    if (text.substr(0, keyword.size()) == keyword) return true;
  }
  return false;
}

void DataReader::read_title() {
  std::string line;
  if (!reader_.next(line)) reader_.fail("empty file (expected a LAMMPS data file)");
  std::string_view text = line;
  if (text.substr(0, std::string_view(kTitlePrefix).size()) != kTitlePrefix) return;
  const auto fields = detail::split_whitespace(text.substr(std::string_view(kTitlePrefix).size()));
  for (std::size_t k = 0; k + 1 < fields.size(); k += 2) {
    if (fields[k] == "step") frame_.step = detail::require_int(reader_, fields[k + 1], "step");
    if (fields[k] == "time") frame_.time = detail::require_double(reader_, fields[k + 1], "time");
    if (fields[k] == "theta") {
      frame_.theta = detail::require_double(reader_, fields[k + 1], "theta");
    }
  }
}

bool DataReader::parse_header_line(std::string_view text) {
  const auto f = detail::split_whitespace(text);
  auto integer = [&] { return detail::require_int(reader_, f[0], "count"); };
  if (f.size() == 2 && f[1] == "atoms") {
    atom_count_ = integer();
  } else if (f.size() == 3 && f[1] == "atom" && f[2] == "types") {
    type_count_ = integer();
  } else if (f.size() == 4 && f[2] == "xlo" && f[3] == "xhi") {
    x_low_ = detail::require_double(reader_, f[0], "xlo");
    frame_.width = detail::require_double(reader_, f[1], "xhi") - *x_low_;
  } else if (f.size() == 4 &&
             ((f[2] == "ylo" && f[3] == "yhi") || (f[2] == "zlo" && f[3] == "zhi"))) {
    detail::require_double(reader_, f[0], f[2]);
    detail::require_double(reader_, f[1], f[3]);
  } else if (f.size() == 6 && f[3] == "xy") {
    reader_.fail("triclinic boxes (xy xz yz) are not supported");
  } else if (f.size() >= 2 && detail::parse_int(f[0]) == 0) {
    // "0 bonds", "0 extra bond per atom", ...: harmless, ignored.
  } else {
    return false;
  }
  return true;
}

std::optional<std::string> DataReader::read_header() {
  std::string line;
  while (reader_.next(line)) {
    const auto text = detail::strip_comment(line);
    if (text.empty()) continue;
    if (is_section_keyword(text)) return std::string(detail::trim(line));
    if (!parse_header_line(text)) {
      reader_.fail(fmt::format("unrecognised header line '{}'", text));
    }
  }
  return std::nullopt;
}

void DataReader::require_header() const {
  if (!atom_count_) reader_.fail("missing header line 'N atoms' before the first section");
  if (*atom_count_ <= 0) reader_.fail(fmt::format("atom count {} is not positive", *atom_count_));
  // Bound the allocation by what the file can hold before allocating: an Atoms row has at least
  // 7 one-character fields and their separators.
  constexpr std::int64_t min_row_bytes = 14;
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(reader_.path(), ec);
  if (!ec && *atom_count_ > static_cast<std::int64_t>(bytes / min_row_bytes))
    reader_.fail(fmt::format("header says {} atoms, but a file of {} bytes holds at most {} Atoms "
                             "rows ({} bytes or more each): refusing to allocate for them",
                             *atom_count_, bytes, bytes / min_row_bytes, min_row_bytes));
  if (!x_low_) reader_.fail("missing header line 'xlo xhi' before the first section");
  if (!(frame_.width > 0.0))
    reader_.fail(fmt::format("box width {} is not positive", frame_.width));
}

std::optional<std::string> DataReader::next_keyword() {
  std::string line;
  while (reader_.next(line)) {
    const auto text = detail::strip_comment(line);
    if (text.empty()) continue;
    if (is_section_keyword(text)) return std::string(detail::trim(line));
    return std::nullopt;  // a data line where a section keyword should be: too many rows
  }
  return std::string();  // end of file
}

template <class Row>
std::optional<std::string> DataReader::read_rows(const std::string& section, std::size_t count,
                                                 Row row) {
  std::string line;
  std::size_t done = 0;
  while (done < count && reader_.next(line)) {
    const auto text = detail::strip_comment(line);
    if (text.empty()) continue;
    if (is_section_keyword(text)) {
      reader_.fail(fmt::format("atom count mismatch: header says {} but section '{}' has {} rows",
                               count, section, done));
    }
    row(detail::split_whitespace(text));
    ++done;
  }
  if (done < count) {
    reader_.fail(
        fmt::format("atom count mismatch: header says {} but section '{}' has {} rows "
                    "before the end of the file",
                    count, section, done));
  }
  auto keyword = next_keyword();
  if (!keyword) {
    reader_.fail(
        fmt::format("atom count mismatch: section '{}' has more than the {} rows the "
                    "header announces",
                    section, count));
  }
  return keyword;
}

std::optional<std::string> DataReader::read_section(const std::string& keyword) {
  const auto name = std::string(detail::split_whitespace(keyword).front());
  const auto atoms = static_cast<std::size_t>(*atom_count_);
  if (name == "Atoms") {
    const auto style = detail::trim(std::string_view(keyword).substr(5));
    if (!style.empty() && style != "# sphere") {
      reader_.fail(fmt::format("unsupported atom style '{}' (expected '# sphere')", style));
    }
    if (has_atoms_) reader_.fail("second Atoms section");
    has_atoms_ = true;
    return read_rows(name, atoms, [&](const auto& f) { parse_atom(f); });
  }
  if (name == "Velocities") {
    if (!has_atoms_) reader_.fail("Velocities section before the Atoms section");
    return read_rows(name, atoms, [&](const auto& f) { parse_velocity(f); });
  }
  if (name == "Masses") {
    if (!type_count_) reader_.fail("Masses section without an 'atom types' header line");
    return read_rows(name, static_cast<std::size_t>(*type_count_), [](const auto&) {});
  }
  reader_.fail(fmt::format("unsupported section '{}'", keyword));
}

void DataReader::parse_atom(const std::vector<std::string_view>& f) {
  if (f.size() != 7 && f.size() != 10) {
    reader_.fail(
        fmt::format("expected 7 columns (atom-ID atom-type diameter density x y z) or 10 "
                    "(with image flags), found {}",
                    f.size()));
  }
  const auto atom_id = detail::require_int(reader_, f[0], "atom-ID");
  detail::require_int(reader_, f[1], "atom-type");
  const double diameter = detail::require_double(reader_, f[2], "diameter");
  if (!(diameter > 0.0)) reader_.fail(fmt::format("diameter {} is not positive", diameter));
  detail::require_double(reader_, f[3], "density");
  double x = detail::require_double(reader_, f[4], "x") - *x_low_;
  const double y = detail::require_double(reader_, f[5], "y");
  detail::require_double(reader_, f[6], "z");
  if (f.size() == 10) {
    const auto image = detail::require_int(reader_, f[7], "image flag ix");
    detail::require_int(reader_, f[8], "image flag iy");
    detail::require_int(reader_, f[9], "image flag iz");
    x += static_cast<double>(image) * frame_.width;
  }
  if (!index_of_id_.emplace(atom_id, frame_.x.size()).second) {
    reader_.fail(fmt::format("duplicate atom-ID {}", atom_id));
  }
  frame_.id.push_back(atom_id - 1);
  frame_.x.push_back(detail::wrap_periodic(x, frame_.width));
  frame_.y.push_back(y);
  frame_.diameter.push_back(diameter);
  if (atom_lines_) atom_lines_->push_back(reader_.line_number());
}

void DataReader::parse_velocity(const std::vector<std::string_view>& f) {
  if (f.size() != 4 && f.size() != 7) {
    reader_.fail(fmt::format("expected 4 columns (atom-ID vx vy vz) or 7 (with wx wy wz), found {}",
                             f.size()));
  }
  const auto atom_id = detail::require_int(reader_, f[0], "atom-ID");
  const auto found = index_of_id_.find(atom_id);
  if (found == index_of_id_.end()) reader_.fail(fmt::format("unknown atom-ID {}", atom_id));
  const std::size_t i = found->second;
  if (has_velocity_[i]) reader_.fail(fmt::format("second velocity for atom-ID {}", atom_id));
  has_velocity_[i] = true;
  frame_.vx[i] = detail::require_double(reader_, f[1], "vx");
  frame_.vy[i] = detail::require_double(reader_, f[2], "vy");
  for (std::size_t k = 3; k < f.size(); ++k) detail::require_double(reader_, f[k], "velocity");
}

Frame DataReader::read() {
  read_title();
  auto keyword = read_header();
  if (!keyword) reader_.fail("no Atoms section");
  require_header();
  has_velocity_.assign(static_cast<std::size_t>(*atom_count_), false);
  frame_.vx.assign(has_velocity_.size(), 0.0);
  frame_.vy.assign(has_velocity_.size(), 0.0);
  while (keyword && !keyword->empty()) keyword = read_section(*keyword);
  if (!has_atoms_) reader_.fail("no Atoms section");
  frame_.phi.assign(frame_.x.size(), 0.0);
  return frame_;
}

}  // namespace

std::vector<int> grain_types(const Frame& frame) {
  if (frame.diameter.empty()) return {};
  const auto [smallest, largest] =
      std::minmax_element(frame.diameter.begin(), frame.diameter.end());
  const double threshold = 0.5 * (*smallest + *largest);
  std::vector<int> types;
  types.reserve(frame.diameter.size());
  for (double d : frame.diameter) types.push_back(d > threshold ? 2 : 1);
  return types;
}

void write_lammps_data(const std::filesystem::path& path, const Frame& frame) {
  check_frame(frame, path.string().c_str());
  std::string out = title_line(frame);
  out += header_block(frame);
  out += atoms_section(frame);
  out += velocities_section(frame);
  write_file_durably(path, out);
}

Frame read_lammps_data(const std::filesystem::path& path, std::vector<int>* atom_lines) {
  if (atom_lines) atom_lines->clear();
  return DataReader(path, atom_lines).read();
}

}  // namespace shields::trajectory
