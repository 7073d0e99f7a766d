#include "shields/trajectory/vtk_writer.hpp"

#include <fmt/format.h>

#include <cmath>
#include <system_error>

#include "shields/base/error.hpp"
#include "shields/base/durable_file.hpp"
#include "shields/trajectory/text_io.hpp"

namespace shields::trajectory {

using detail::format_double;

namespace {

// A DataArray element whose values come from value(i, component) for i < count.
template <class Value>
std::string data_array(const char* type, const char* name, int components, std::size_t count,
                       Value value) {
  std::string out = fmt::format("        <DataArray type=\"{}\" Name=\"{}\"", type, name);
  if (components > 1) out += fmt::format(" NumberOfComponents=\"{}\"", components);
  out += " format=\"ascii\">\n         ";
  for (std::size_t i = 0; i < count; ++i) {
    for (int c = 0; c < components; ++c) out += ' ' + value(i, c);
  }
  return out + "\n        </DataArray>\n";
}

std::string field_data(const Frame& frame) {
  std::string out = "    <FieldData>\n";
  auto scalar = [&](const char* type, const char* name, const std::string& value) {
    out += fmt::format(
        "      <DataArray type=\"{}\" Name=\"{}\" NumberOfTuples=\"1\" format=\"ascii\">{}"
        "</DataArray>\n",
        type, name, value);
  };
  scalar("Float64", "TimeValue", format_double(frame.time));
  scalar("Int64", "step", std::to_string(frame.step));
  scalar("Float64", "theta", format_double(frame.theta));
  scalar("Float64", "width", format_double(frame.width));
  return out + "    </FieldData>\n";
}

std::string point_data(const Frame& frame) {
  const std::size_t n = grain_count(frame);
  auto vector3 = [](const std::vector<double>& a, const std::vector<double>& b) {
    return [&a, &b](std::size_t i, int c) {
      return c == 0 ? format_double(a[i]) : c == 1 ? format_double(b[i]) : std::string("0");
    };
  };
  std::string out = "      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n";
  out += data_array("Float64", "radius", 1, n,
                    [&](std::size_t i, int) { return format_double(0.5 * frame.diameter[i]); });
  out += data_array("Float64", "velocity", 3, n, vector3(frame.vx, frame.vy));
  out += data_array("Float64", "speed", 1, n, [&](std::size_t i, int) {
    return format_double(std::hypot(frame.vx[i], frame.vy[i]));
  });
  out += data_array("Float64", "phi", 1, n,
                    [&](std::size_t i, int) { return format_double(frame.phi[i]); });
  out += data_array("Int64", "id", 1, n,
                    [&](std::size_t i, int) { return std::to_string(frame.id[i]); });
  if (has_forces(frame)) out += data_array("Float64", "force", 3, n, vector3(frame.fx, frame.fy));
  if (has_spin(frame))
    out += data_array("Float64", "angular_velocity", 1, n,
                      [&](std::size_t i, int) { return format_double(frame.omega[i]); });
  if (has_moment(frame)) {  // M^i (xx, xy, yx, yy) and p_i = -tr(M^i)/2, docs/model.md §5
    out += data_array("Float64", "moment", 4, n, [&](std::size_t i, int c) {
      return format_double(frame.moment[4 * i + static_cast<std::size_t>(c)]);
    });
    out += data_array("Float64", "pressure", 1, n,
                      [&](std::size_t i, int) { return format_double(grain_pressure(frame, i)); });
  }
  return out + "      </PointData>\n";
}

std::string points_and_verts(const Frame& frame) {
  const std::size_t n = grain_count(frame);
  std::string out = "      <Points>\n";
  out += data_array("Float64", "Points", 3, n, [&](std::size_t i, int c) {
    return c == 0 ? format_double(frame.x[i]) : c == 1 ? format_double(frame.y[i]) : "0";
  });
  out += "      </Points>\n      <Verts>\n";
  out += data_array("Int64", "connectivity", 1, n,
                    [](std::size_t i, int) { return std::to_string(i); });
  out += data_array("Int64", "offsets", 1, n,
                    [](std::size_t i, int) { return std::to_string(i + 1); });
  return out + "      </Verts>\n";
}

}  // namespace

void write_vtp(const std::filesystem::path& path, const Frame& frame) {
  check_frame(frame, path.string().c_str());
  const std::size_t n = grain_count(frame);
  std::string out =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\">\n  <PolyData>\n";
  out += field_data(frame);
  out += fmt::format(
      "    <Piece NumberOfPoints=\"{0}\" NumberOfVerts=\"{0}\" NumberOfLines=\"0\" "
      "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n",
      n);
  out += point_data(frame);
  out += points_and_verts(frame);
  out += "    </Piece>\n  </PolyData>\n</VTKFile>\n";
  write_file_durably(path, out);
}

std::filesystem::path VtkSeriesWriter::collection_path() const {
  return directory_ / (basename_ + ".pvd");
}

std::filesystem::path VtkSeriesWriter::frame_path(std::int64_t step) const {
  return directory_ / fmt::format("{}_{:09d}.vtp", basename_, step);
}

void VtkSeriesWriter::open(const std::filesystem::path& directory, const std::string& basename) {
  close();
  std::error_code ec;
  std::filesystem::create_directories(directory, ec);
  if (ec) detail::fail_file(directory, "cannot create directory: " + ec.message());
  directory_ = directory;
  basename_ = basename;
  entries_.clear();
  open_ = true;
  write_collection();
}

std::size_t VtkSeriesWriter::open_append(const std::filesystem::path& directory,
                                         const std::string& basename, std::int64_t after_step,
                                         std::optional<std::size_t> expected) {
  close();
  directory_ = directory;
  basename_ = basename;
  entries_.clear();
  detail::LineReader reader(collection_path());
  std::string line;
  std::vector<std::string> later;
  while (reader.next(line)) {
    if (line.find("<DataSet ") == std::string::npos) continue;
    const auto file = detail::xml_attribute(line, "file");
    const auto prefix = basename + "_";
    if (file.rfind(prefix, 0) != 0 || file.size() < prefix.size() + 9) {
      reader.fail(fmt::format("data set file '{}' is not named {}<step>.vtp", file, prefix));
    }
    const auto step =
        detail::require_int(reader, file.substr(prefix.size(), 9), "step in file name");
    const auto time = detail::require_double(reader, detail::xml_attribute(line, "timestep"), "timestep");
    if (step <= after_step) {
      entries_.push_back({time, step});
    } else {
      later.push_back(file);
    }
  }
  detail::check_frames_kept(collection_path(), entries_.size(), expected, after_step);
  for (const auto& file : later) std::filesystem::remove(directory / file);
  open_ = true;
  write_collection();
  return entries_.size();
}

std::filesystem::path VtkSeriesWriter::append(const Frame& frame) {
  if (!open_) throw Error("VTK series: append() before open()");
  const auto path = frame_path(frame.step);
  write_vtp(path, frame);
  entries_.push_back({frame.time, frame.step});
  write_collection();
  return path;
}

void VtkSeriesWriter::close() {
  open_ = false;
}

void VtkSeriesWriter::write_collection() const {
  std::string out =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      "  <Collection>\n";
  for (const auto& entry : entries_) {
    out += fmt::format("    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>\n",
                       format_double(entry.time), frame_path(entry.step).filename().string());
  }
  out += "  </Collection>\n</VTKFile>\n";
  write_file_durably(collection_path(), out);
}

}  // namespace shields::trajectory
