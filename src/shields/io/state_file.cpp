#include "shields/io/state_file.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>

#include "shields/engine/state_check.hpp"
#include "shields/io/checkpoint.hpp"
#include "shields/base/error.hpp"
#include "shields/base/durable_file.hpp"
#include "shields/trajectory/lammps_data.hpp"

namespace shields::io {

void write_state_csv(const std::filesystem::path& path, const State& state, const Model& model,
                     double time, double theta, const std::vector<GrainMoment>* moments) {
  const State s = state.sorted_by_id();
  std::vector<std::size_t> row_of_id;  // moments are in the internal order of `state`
  if (moments) {
    std::vector<std::size_t> order(state.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return state.id[a] < state.id[b]; });
    row_of_id = std::move(order);
  }
  std::string out;
  out += "# shields state\n";
  out += fmt::format("# width = {:.17g}\n# theta = {:.17g}\n# time = {:.17g}\n", s.width,
                     theta, time);
  // Frictional runs add the angular velocity; frictionless ones have none (docs/formats.md).
  const bool spin = model.frictional();
  out += spin ? "id,species,diameter,x,y,vx,vy,omega" : "id,species,diameter,x,y,vx,vy";
  out += moments ? ",moment_xx,moment_xy,moment_yx,moment_yy,pressure\n" : "\n";
  for (std::size_t i = 0; i < s.size(); ++i) {
    require_finite({s.x[i], s.y[i], s.vx[i], s.vy[i], s.omega[i]}, [&] {
      return fmt::format("{} (grain id {})", path.filename().string(), s.id[i]);
    });
    out += fmt::format("{},{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}", s.id[i],
                       static_cast<int>(s.species[i]), model.species[s.species[i]].diameter,
                       s.x[i], s.y[i], s.vx[i], s.vy[i]);
    if (spin) out += fmt::format(",{:.17g}", s.omega[i]);
    if (moments) {
      const GrainMoment& m = (*moments)[row_of_id[i]];
      out += fmt::format(",{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}", m[0], m[1], m[2], m[3],
                         -0.5 * (m[0] + m[3]));
    }
    out += "\n";
  }
  write_file_durably(path, out);
}

namespace {

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) {
    cell.erase(0, cell.find_first_not_of(" \t\r"));
    cell.erase(cell.find_last_not_of(" \t\r") + 1);
    cells.push_back(cell);
  }
  return cells;
}

double parse_number(const std::string& text, const std::string& where, const std::string& column) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v))
    throw Error(fmt::format("{}: column '{}': '{}' is not a finite number", where, column, text));
  return v;
}

// A grain id: an exact integer, 0 to 2^53 ("1.5" and "1e30" are refused, not rounded or wrapped).
std::int64_t parse_id(const std::string& text, const std::string& where) {
  std::int64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  constexpr std::int64_t max_id = std::int64_t{1} << 53;
  if (text.empty() || ec != std::errc{} || end != text.data() + text.size() || v < 0 || v > max_id)
    throw Error(fmt::format("{}: column 'id': '{}' is not an integer from 0 to {}", where, text,
                            max_id));
  return v;
}

// A metadata line "# key = value": width, theta and time, when present, must be numbers (width
// > 0): a present but invalid value is an error, never ignored.
void read_metadata(const std::string& line, const std::string& where, LoadedState& out) {
  const auto eq = line.find('=');
  if (eq == std::string::npos) return;
  auto trim = [](std::string s) {
    s.erase(0, s.find_first_not_of(" \t\r#"));
    s.erase(s.find_last_not_of(" \t\r") + 1);
    return s;
  };
  const std::string key = trim(line.substr(0, eq)), value = trim(line.substr(eq + 1));
  if (key != "width" && key != "theta" && key != "time") return;
  double v = 0;
  const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
  const bool number = !value.empty() && ec == std::errc{} && end == value.data() + value.size() &&
                      std::isfinite(v);
  if (!number || (key == "width" && !(v > 0)) || (key != "time" && v < 0))
    throw Error(fmt::format("{}: '# {} = {}': {} must be a finite number{}", where, key, value,
                            key, key == "width" ? " > 0" : " >= 0"));
  if (key == "width") out.state.width = v;
  if (key == "theta") out.theta = v;
  if (key == "time") out.time = v;
}

}  // namespace

LoadedState read_state_csv(const std::filesystem::path& path, double size_ratio) {
  check_input_file(path, "start state");
  std::ifstream in(path);
  if (!in) throw Error(fmt::format("cannot read start state '{}'", path.string()));
  LoadedState out;
  out.file = path.string();
  std::map<std::string, int> col;
  std::string line;
  int line_no = 0;
  bool have_id = false;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string where = fmt::format("{}:{}", path.string(), line_no);
    if (line_no == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);  // a UTF-8 BOM
    if (line.empty() || line == "\r") continue;
    if (line[0] == '#') {
      read_metadata(line, where, out);
      continue;
    }
    auto cells = split_csv(line);
    if (col.empty()) {
      for (std::size_t k = 0; k < cells.size(); ++k)
        if (!col.emplace(cells[k], static_cast<int>(k)).second)
          throw Error(fmt::format("{}: header names column '{}' twice", where, cells[k]));
      for (const char* need : {"x", "y", "diameter"})
        if (!col.count(need))
          throw Error(fmt::format("{}: header lacks column '{}' (needs x, y, diameter)", where, need));
      have_id = col.count("id") > 0;
      continue;
    }
    if (cells.size() != col.size())
      throw Error(fmt::format("{}: {} fields, header has {}", where, cells.size(), col.size()));
    auto get = [&](const char* name) { return parse_number(cells[col.at(name)], where, name); };
    const double d = get("diameter");
    int species;
    if (std::abs(d - 1.0) < 1e-9) species = 0;
    else if (std::abs(d - size_ratio) < 1e-9) species = 1;
    else
      throw Error(fmt::format("{}: diameter {} is neither 1 (small) nor system.size_ratio = {}",
                              where, d, size_ratio));
    const std::size_t i = out.state.size();
    out.state.resize(i + 1);
    out.state.x[i] = get("x");
    out.state.y[i] = get("y");
    out.state.vx[i] = col.count("vx") ? get("vx") : 0.0;
    out.state.vy[i] = col.count("vy") ? get("vy") : 0.0;
    out.state.omega[i] = col.count("omega") ? get("omega") : 0.0;
    out.state.species[i] = static_cast<std::uint8_t>(species);
    out.state.id[i] = have_id ? parse_id(cells[col.at("id")], where) : static_cast<std::int64_t>(i);
    out.lines.push_back(line_no);
  }
  if (col.empty()) throw Error(fmt::format("{}: no header line", path.string()));
  if (out.state.size() < 2) throw Error(fmt::format("{}: fewer than two grains", path.string()));
  return out;
}

LoadedState read_lammps_state(const std::filesystem::path& path, double size_ratio) {
  LoadedState out;
  const trajectory::Frame f = trajectory::read_lammps_data(path, &out.lines);
  out.file = path.string();
  out.state.width = f.width;
  out.theta = f.theta;
  out.time = f.time;
  const std::size_t n = f.x.size();
  out.state.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double d = f.diameter[i];
    if (std::abs(d - 1.0) < 1e-9) out.state.species[i] = 0;
    else if (std::abs(d - size_ratio) < 1e-9) out.state.species[i] = 1;
    else
      throw Error(fmt::format("{}:{}: atom {} has diameter {}, neither 1 (small) nor "
                              "system.size_ratio = {}",
                              path.string(), i < out.lines.size() ? out.lines[i] : 0, f.id[i] + 1,
                              d, size_ratio));
    out.state.x[i] = f.x[i];
    out.state.y[i] = f.y[i];
    out.state.vx[i] = f.vx.empty() ? 0.0 : f.vx[i];
    out.state.vy[i] = f.vy.empty() ? 0.0 : f.vy[i];
    out.state.id[i] = f.id[i];
  }
  return out;
}

void check_start_state(const LoadedState& loaded, double size_ratio) {
  check_state(loaded.state, size_ratio, start_state_limits, [&](std::size_t i) {
    if (i < loaded.lines.size())
      return fmt::format("{}:{}: grain id {}", loaded.file, loaded.lines[i], loaded.state.id[i]);
    return fmt::format("{}: grain id {}", loaded.file, loaded.state.id[i]);
  });
}

LoadedState load_start_state(const std::string& start_from, double size_ratio) {
  namespace fs = std::filesystem;
  fs::path p(start_from);
  std::error_code ec;
  if (fs::is_directory(p, ec)) {
    if (fs::exists(p / "final_state.csv")) return read_state_csv(p / "final_state.csv", size_ratio);
    if (fs::exists(p / "checkpoint.bin")) p = p / "checkpoint.bin";
    else
      throw Error(fmt::format("run.start_from = '{}': directory has neither final_state.csv nor "
                              "checkpoint.bin (did that run finish?)",
                              start_from));
  }
  if (!fs::exists(p, ec)) throw Error(fmt::format("run.start_from = '{}': no such file", start_from));
  if (p.extension() == ".data" || p.extension() == ".lmp") return read_lammps_state(p, size_ratio);
  if (p.extension() == ".bin") {
    const Checkpoint c = read_checkpoint(p);
    const RunInfo run = get_run(c);
    LoadedState out;
    out.file = p.string();
    out.state = get_state(c).state.sorted_by_id();
    if (!(out.state.width > 0) || !std::isfinite(out.state.width))
      throw Error(fmt::format("run.start_from = '{}': the checkpoint's width {} is not a finite "
                              "number > 0",
                              start_from, out.state.width));
    out.theta = run.theta;
    out.time = static_cast<double>(run.step) * run.dt;
    return out;
  }
  return read_state_csv(p, size_ratio);
}

}  // namespace shields::io
