#include "shields/trajectory/frame_csv.hpp"

#include <fmt/format.h>

#include <array>
#include <unordered_set>

#include "shields/base/error.hpp"
#include "shields/base/durable_file.hpp"
#include "shields/trajectory/text_io.hpp"

namespace shields::trajectory {

using detail::LineReader;

namespace {

enum Column { kId, kX, kY, kVx, kVy, kDiameter, kPhi, kFx, kFy, kOmega, kColumnCount };
constexpr std::array<const char*, kColumnCount> kColumnNames = {
    "id", "x", "y", "vx", "vy", "diameter", "phi", "fx", "fy", "omega"};

// Position of each known column in the file, or -1 when absent.
using ColumnMap = std::array<int, kColumnCount>;

void append_metadata(std::string& out, const Frame& frame) {
  out += "# shields frame\n";
  out += fmt::format("# step = {}\n", frame.step);
  out += fmt::format("# time = {}\n", detail::format_double(frame.time));
  out += fmt::format("# theta = {}\n", detail::format_double(frame.theta));
  out += fmt::format("# width = {}\n", detail::format_double(frame.width));
}

void append_row(std::string& out, const Frame& frame, std::size_t i) {
  using detail::format_double;
  out +=
      fmt::format("{},{},{},{},{},{},{}", frame.id[i], format_double(frame.x[i]),
                  format_double(frame.y[i]), format_double(frame.vx[i]), format_double(frame.vy[i]),
                  format_double(frame.diameter[i]), format_double(frame.phi[i]));
  if (has_forces(frame)) {
    out += fmt::format(",{},{}", format_double(frame.fx[i]), format_double(frame.fy[i]));
  }
  if (has_spin(frame)) {
    out += ',';
    out += format_double(frame.omega[i]);
  }
  out += '\n';
}

int column_index(std::string_view name) {
  for (int c = 0; c < kColumnCount; ++c) {
    if (name == kColumnNames[c]) return c;
  }
  return -1;
}

ColumnMap parse_header(const LineReader& reader, std::string_view line) {
  ColumnMap map;
  map.fill(-1);
  const auto names = detail::split_commas(line);
  for (std::size_t position = 0; position < names.size(); ++position) {
    const int c = column_index(names[position]);
    if (c < 0) {
      reader.fail(
          fmt::format("unknown column '{}' in header (expected names among "
                      "id,x,y,vx,vy,diameter,phi,fx,fy,omega)",
                      names[position]));
    }
    if (map[c] >= 0) reader.fail(fmt::format("duplicate column '{}' in header", names[position]));
    map[c] = static_cast<int>(position);
  }
  for (int c : {kX, kY, kDiameter}) {
    if (map[c] < 0) {
      reader.fail(fmt::format("header lacks the required column '{}' (need x,y,diameter)",
                              kColumnNames[c]));
    }
  }
  if ((map[kVx] < 0) != (map[kVy] < 0)) reader.fail("header must have both vx and vy, or neither");
  if ((map[kFx] < 0) != (map[kFy] < 0)) reader.fail("header must have both fx and fy, or neither");
  return map;
}

// A '# key = value' comment: sets step/time/theta/width; other comments are ignored.
void parse_metadata(const LineReader& reader, std::string_view comment, Frame& frame,
                    bool& has_width) {
  const auto equals = comment.find('=');
  if (equals == std::string_view::npos) return;
  const auto key = detail::trim(comment.substr(1, equals - 1));
  const auto value = detail::trim(comment.substr(equals + 1));
  if (key == "step") frame.step = detail::require_int(reader, value, "step");
  if (key == "time") frame.time = detail::require_double(reader, value, "time");
  if (key == "theta") frame.theta = detail::require_double(reader, value, "theta");
  if (key == "width") {
    frame.width = detail::require_double(reader, value, "width");
    has_width = true;
  }
}

void parse_row(const LineReader& reader, std::string_view line, const ColumnMap& map,
               std::size_t column_count, Frame& frame) {
  const auto fields = detail::split_commas(line);
  if (fields.size() != column_count) {
    reader.fail(fmt::format("expected {} columns, found {}", column_count, fields.size()));
  }
  auto number = [&](Column c, double fallback) {
    return map[c] < 0 ? fallback : detail::require_double(reader, fields[map[c]], kColumnNames[c]);
  };
  const auto row = static_cast<std::int64_t>(frame.x.size());
  frame.id.push_back(map[kId] < 0 ? row : detail::require_int(reader, fields[map[kId]], "id"));
  frame.x.push_back(number(kX, 0.0));
  frame.y.push_back(number(kY, 0.0));
  frame.vx.push_back(number(kVx, 0.0));
  frame.vy.push_back(number(kVy, 0.0));
  frame.diameter.push_back(number(kDiameter, 0.0));
  frame.phi.push_back(number(kPhi, 0.0));
  if (map[kFx] >= 0) {
    frame.fx.push_back(number(kFx, 0.0));
    frame.fy.push_back(number(kFy, 0.0));
  }
  if (map[kOmega] >= 0) frame.omega.push_back(number(kOmega, 0.0));
  if (!(frame.diameter.back() > 0.0)) {
    reader.fail(fmt::format("diameter {} is not positive", frame.diameter.back()));
  }
}

void check_width(const std::filesystem::path& path, const Frame& frame, bool has_width) {
  if (!has_width) {
    detail::fail_file(path, "no width: pass one or add a '# width = W' comment line");
  }
  if (!(frame.width > 0.0)) {
    detail::fail_file(path, fmt::format("width {} is not positive", frame.width));
  }
}

}  // namespace

void write_frame_csv(const std::filesystem::path& path, const Frame& frame) {
  check_frame(frame, path.string().c_str());
  std::string out;
  append_metadata(out, frame);
  out += has_forces(frame) ? "id,x,y,vx,vy,diameter,phi,fx,fy" : "id,x,y,vx,vy,diameter,phi";
  out += has_spin(frame) ? ",omega\n" : "\n";
  for (std::size_t i = 0; i < grain_count(frame); ++i) append_row(out, frame, i);
  write_file_durably(path, out);
}

Frame read_frame_csv(const std::filesystem::path& path, std::optional<double> width) {
  LineReader reader(path);
  Frame frame;
  bool has_width = false;
  std::optional<ColumnMap> map;
  std::size_t column_count = 0;
  std::unordered_set<std::int64_t> ids;
  std::string line;
  while (reader.next(line)) {
    const auto text = detail::trim(line);
    if (text.empty()) continue;
    if (text.front() == '#') {
      parse_metadata(reader, text, frame, has_width);
    } else if (!map) {
      if (detail::parse_double(detail::split_commas(text).front())) {
        reader.fail("missing header line (expected column names such as x,y,diameter)");
      }
      map = parse_header(reader, text);
      column_count = detail::split_commas(text).size();
    } else {
      parse_row(reader, text, *map, column_count, frame);
      if (!ids.insert(frame.id.back()).second) {
        reader.fail(fmt::format("duplicate id {}", frame.id.back()));
      }
    }
  }
  if (!map) detail::fail_file(path, "missing header line (file has no data)");
  if (frame.x.empty()) detail::fail_file(path, "no grains after the header");
  if (width) {
    frame.width = *width;
    has_width = true;
  }
  check_width(path, frame, has_width);
  for (auto& x : frame.x) x = detail::wrap_periodic(x, frame.width);
  check_read_frame(frame, path.string());
  return frame;
}

}  // namespace shields::trajectory
