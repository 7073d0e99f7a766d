#include "shields/trajectory/vtk_reader.hpp"

#include <fmt/format.h>

#include <map>
#include <string>

#include "shields/trajectory/text_io.hpp"

namespace shields::trajectory {

namespace fs = std::filesystem;

namespace {

struct DataArray {
  std::vector<std::string> values;
  std::size_t components = 1;
  int line = 0;
};

// Every <DataArray> of the file by name: a field datum on one line, a point array as the writer
// lays it out (start tag, one line of values, end tag). `points`: the Piece's NumberOfPoints.
std::map<std::string, DataArray> data_arrays(detail::LineReader& reader, std::int64_t& points) {
  std::map<std::string, DataArray> arrays;
  std::string line;
  points = -1;
  while (reader.next(line)) {
    if (line.find("<Piece ") != std::string::npos)
      points = detail::require_int(reader, detail::xml_attribute(line, "NumberOfPoints"), "NumberOfPoints");
    if (line.find("<DataArray ") == std::string::npos) continue;
    const std::string name = detail::xml_attribute(line, "Name");
    if (name.empty()) reader.fail("a DataArray without a Name");
    if (arrays.count(name)) reader.fail(fmt::format("a second DataArray '{}'", name));
    DataArray a;
    a.line = reader.line_number();
    const std::string c = detail::xml_attribute(line, "NumberOfComponents");
    if (!c.empty()) a.components = static_cast<std::size_t>(detail::require_int(reader, c, "NumberOfComponents"));
    if (detail::xml_attribute(line, "format") != "ascii")
      reader.fail(fmt::format("DataArray '{}' is not format=\"ascii\" (shields writes ASCII)", name));
    std::string text;
    const auto close = line.find("</DataArray>");
    if (close != std::string::npos) {
      const auto open_end = line.find('>');
      text = line.substr(open_end + 1, close - open_end - 1);
    } else {
      if (!reader.next(text)) reader.fail(fmt::format("the file ends inside DataArray '{}'", name));
      std::string end;
      if (!reader.next(end) || detail::trim(end) != "</DataArray>")
        reader.fail(fmt::format("DataArray '{}': expected </DataArray> after its line of values", name));
    }
    for (auto v : detail::split_whitespace(text)) a.values.emplace_back(v);
    arrays.emplace(name, std::move(a));
  }
  return arrays;
}

}  // namespace

std::vector<fs::path> vtk_series_files(const fs::path& pvd) {
  detail::LineReader reader(pvd);
  std::vector<fs::path> files;
  std::string line;
  bool collection = false;
  while (reader.next(line)) {
    if (line.find("<VTKFile ") != std::string::npos) {
      if (detail::xml_attribute(line, "type") != "Collection") reader.fail("not a VTK Collection (.pvd) file");
      collection = true;
    }
    if (line.find("<DataSet ") == std::string::npos) continue;
    const std::string file = detail::xml_attribute(line, "file");
    if (file.empty()) reader.fail("a DataSet without a file");
    files.push_back(pvd.parent_path() / file);
  }
  if (!collection) detail::fail_file(pvd, "not a VTK Collection (.pvd) file: no <VTKFile type=\"Collection\">");
  return files;
}

Frame read_vtp(const fs::path& path) {
  detail::LineReader reader(path);
  std::int64_t points = -1;
  const auto arrays = data_arrays(reader, points);
  if (points < 0) detail::fail_file(path, "no <Piece NumberOfPoints=...>: not a .vtp frame shields wrote");
  const auto n = static_cast<std::size_t>(points);
  // The values of array `name` (`components` each per grain; tuples = 1 for field data).
  auto values = [&](const char* name, std::size_t components, std::size_t tuples,
                    bool required) -> const DataArray* {
    const auto it = arrays.find(name);
    if (it == arrays.end()) {
      if (required) detail::fail_file(path, fmt::format("no DataArray '{}': not a .vtp frame shields wrote", name));
      return nullptr;
    }
    const DataArray& a = it->second;
    if (a.components != components || a.values.size() != components * tuples)
      detail::fail_file(path, fmt::format("line {}: DataArray '{}' has {} values of {} "
                                          "component(s); expected {} of {}",
                                          a.line, name, a.values.size(), a.components,
                                          components * tuples, components));
    return &a;
  };
  auto number = [&](const DataArray& a, std::size_t k, const char* name) {
    const auto v = detail::parse_double(a.values[k]);
    if (!v) detail::fail_file(path, fmt::format("line {}: DataArray '{}': '{}' is not a finite number", a.line, name, a.values[k]));
    return *v;
  };
  auto column = [&](const char* name, std::size_t components, std::size_t component,
                    std::vector<double>& out, bool required) {
    const DataArray* a = values(name, components, n, required);
    if (!a) return;
    out.resize(n);
    for (std::size_t i = 0; i < n; ++i) out[i] = number(*a, i * components + component, name);
  };
  Frame f;
  f.time = number(*values("TimeValue", 1, 1, true), 0, "TimeValue");
  f.theta = number(*values("theta", 1, 1, true), 0, "theta");
  f.width = number(*values("width", 1, 1, true), 0, "width");
  const DataArray& step = *values("step", 1, 1, true);
  const auto s = detail::parse_int(step.values[0]);
  if (!s) detail::fail_file(path, fmt::format("line {}: step '{}' is not an integer", step.line, step.values[0]));
  f.step = *s;
  column("Points", 3, 0, f.x, true);
  column("Points", 3, 1, f.y, true);
  column("velocity", 3, 0, f.vx, true);
  column("velocity", 3, 1, f.vy, true);
  column("radius", 1, 0, f.diameter, true);
  for (auto& d : f.diameter) d *= 2;  // write_vtp writes 0.5 D_i: exact both ways
  column("phi", 1, 0, f.phi, true);
  column("force", 3, 0, f.fx, false);
  column("force", 3, 1, f.fy, false);
  column("angular_velocity", 1, 0, f.omega, false);
  if (const DataArray* m = values("moment", 4, n, false)) {  // output.grain_stress
    f.moment.resize(4 * n);
    for (std::size_t k = 0; k < 4 * n; ++k) f.moment[k] = number(*m, k, "moment");
  }
  const DataArray& ids = *values("id", 1, n, true);
  f.id.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto id = detail::parse_int(ids.values[i]);
    if (!id) detail::fail_file(path, fmt::format("line {}: id '{}' is not an integer", ids.line, ids.values[i]));
    f.id[i] = *id;
  }
  check_read_frame(f, path.string());
  return f;
}

}  // namespace shields::trajectory
