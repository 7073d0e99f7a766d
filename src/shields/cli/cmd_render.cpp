// `shields render DIR [--frame N|last] [--color velocity|phi] --out bed.png [--movie out.mp4]`:
// draws a run's bed to scale (python/render.py, matplotlib) with the fluid-velocity profile beside
// it. Frames come from the run's trajectory (H5MD or CSV frames) or, for `last`, its final state.
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include <fmt/format.h>

#include "shields/cli/commands.hpp"
#include "shields/engine/simulation.hpp"
#include "shields/io/state_file.hpp"
#include "shields/io/trajectory_output.hpp"
#include "shields/base/error.hpp"
#include "shields/model/options.hpp"
#include "shields/run/run_lock.hpp"
#include "shields/base/durable_file.hpp"
#include "shields/trajectory/frame_csv.hpp"
#include "shields/trajectory/run_frames.hpp"

namespace shields::cli {

namespace fs = std::filesystem;

namespace {

std::string env_or(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v && *v ? v : fallback;
}

// A frame index: digits only (no sign, no "0x"), below the run's frame count.
std::size_t parse_frame_index(const std::string& text, const fs::path& dir) {
  const bool digits = !text.empty() && text.size() <= 18 &&
                      std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
  if (!digits)
    throw Error(fmt::format("--frame '{}': give a frame index (0, 1, ...) or 'last'", text));
  const std::size_t index = std::stoull(text);
  const std::size_t n = trajectory::any_frame_count(dir);
  if (n == 0) throw Error(fmt::format("--frame {}: '{}' has no frames: {}", index, dir.string(),
                                      trajectory::no_frames_reason(dir)));
  if (index >= n)
    throw Error(fmt::format("--frame {}: the run has {} trajectory frames (0 to {})", index, n,
                            n - 1));
  return index;
}

// An output file render can write: not a directory, with an extension (matplotlib would add
// ".png" silently), in an existing directory.
void check_output_path(const std::string& option, const fs::path& out) {
  std::error_code ec;
  if (fs::is_directory(out, ec))
    throw Error(fmt::format("{} '{}' is a directory: give a file name, e.g. '{}'", option,
                            out.string(), (out / "bed.png").string()));
  if (!out.has_extension())
    throw Error(fmt::format("{} '{}' has no extension: give e.g. '{}.{}'", option, out.string(),
                            out.string(), option == "--movie" ? "mp4" : "png"));
  shields::check_output_path(out);  // a device, fifo or socket is refused, never written
  const fs::path parent = out.parent_path().empty() ? fs::path(".") : out.parent_path();
  if (!fs::is_directory(parent, ec))
    throw Error(fmt::format("{} '{}': directory '{}' does not exist", option, out.string(),
                            parent.string()));
}

// A frame render.py can draw: finite positions inside a box of a sensible size, diameters of a
// grain (refused with the frame's time and the grain, not a traceback from the plotting code).
trajectory::Frame renderable(trajectory::Frame f, const fs::path& dir) {
  constexpr double max_extent = 1e6, max_diameter = 100;
  if (!(f.width > 0 && f.width <= max_extent))
    throw Error(fmt::format("'{}': frame at t = {} has width {}: not a bed render can draw (0 to "
                            "{:.0e} D_s)", dir.string(), f.time, f.width, max_extent));
  for (std::size_t i = 0; i < f.x.size(); ++i) {
    const double d = i < f.diameter.size() ? f.diameter[i] : 1.0;
    if (!(d > 0 && d <= max_diameter) || !std::isfinite(f.x[i]) || !std::isfinite(f.y[i]) ||
        std::abs(f.y[i]) > max_extent)
      throw Error(fmt::format("'{}': frame at t = {}: grain id {} at ({}, {}) with diameter {} is "
                              "not one render can draw (diameters up to {} D_s, heights up to "
                              "{:.0e})",
                              dir.string(), f.time, i < f.id.size() ? f.id[i] : std::int64_t(i),
                              f.x[i], f.y[i], d, max_diameter, max_extent));
  }
  return f;
}

// Frame `index` of the run's trajectory in any format it writes (H5MD, CSV, VTK, LAMMPS dump); a
// dump has no time: the step times the run's dt (its config.toml), as Python's reader does.
trajectory::Frame trajectory_frame(const fs::path& dir, std::size_t index) {
  trajectory::Frame f = trajectory::read_any_frame(dir, index);
  if (std::isnan(f.time) && fs::exists(dir / "config.toml")) {
    // The run's dt, read once per run directory (a movie reads every frame).
    static fs::path dt_dir;
    static double dt = 0;
    if (dt_dir != dir)
      dt = Model::from_params(ParamSet::from_toml_file(dir / "config.toml")).dt, dt_dir = dir;
    f.time = static_cast<double>(f.step) * dt;
  }
  return renderable(std::move(f), dir);
}

// The final state with φ computed by the engine from the run's own configuration.
trajectory::Frame final_frame(const fs::path& dir) {
  if (!fs::exists(dir / "final_state.csv") || !fs::exists(dir / "config.toml"))
    throw Error(fmt::format("'{}' holds no finished run (final_state.csv and config.toml)",
                            dir.string()));
  ParamSet params = ParamSet::from_toml_file(dir / "config.toml");
  Model model = Model::from_params(params);
  io::LoadedState s = io::read_state_csv(dir / "final_state.csv", model.size_ratio);
  if (s.theta) model.set_theta(*s.theta);
  Simulation sim(model, s.state);
  trajectory::Frame f = io::make_frame(sim, false);
  f.time = s.time.value_or(0.0);
  return f;
}

// The fluid-velocity profile of the snapshot closest in time to t, as render.py's PROFILE.csv:
// '# time = t' of that snapshot (it may differ from the frame's: render says so), then y and
// fluid_velocity of its layers: the column's u(y) (fluid_u) with the coupled fluid, else the
// mean u_i of the layer's grains, whose empty layers (no grains, empty fields) are left out.
// Empty path if the run has no profiles.csv or no usable snapshot.
fs::path profile_for(const fs::path& dir, double t, const fs::path& tmp) {
  std::ifstream in(dir / "profiles.csv");
  if (!in) return {};
  std::string line;
  std::getline(in, line);
  std::map<std::string, std::size_t> col;
  {
    std::stringstream ss(line);
    std::string c;
    std::size_t k = 0;
    while (std::getline(ss, c, ',')) col[c] = k++;
  }
  if (!col.count("t") || !col.count("y") || !col.count("fluid_velocity")) return {};
  const std::size_t c_u = col.count("fluid_u") ? col["fluid_u"] : col["fluid_velocity"];
  std::map<double, std::vector<std::pair<double, double>>> snapshots;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    cells.resize(std::max(cells.size(), col.size()));  // trailing empty fields
    try {
      if (cells[c_u].empty()) continue;  // an empty layer
      snapshots[std::stod(cells[col["t"]])].push_back(
          {std::stod(cells[col["y"]]), std::stod(cells[c_u])});
    } catch (const std::exception&) {
      continue;  // a row render cannot read: left out of the panel
    }
  }
  if (snapshots.empty()) return {};
  auto best = snapshots.begin();
  for (auto it = snapshots.begin(); it != snapshots.end(); ++it)
    if (std::abs(it->first - t) < std::abs(best->first - t)) best = it;
  const fs::path out = tmp / fmt::format("profile_{:.17g}.csv", t);
  std::ofstream f(out);
  f << fmt::format("# time = {:.17g}\n", best->first) << "y,fluid_velocity\n";
  for (auto [y, u] : best->second) f << fmt::format("{:.17g},{:.17g}\n", y, u);
  return out;
}

int run_python(const std::string& args) {
  // render.py: in $SHIELDS_PYTHON_DIR when set; else installed beside the binary
  // (bin/../share/shields/python), or in the source tree above a build tree (build/bin/../..).
  std::vector<fs::path> tries;
  if (const char* dir = std::getenv("SHIELDS_PYTHON_DIR")) {
    tries.push_back(fs::path(dir) / "render.py");
  } else if (const fs::path bin = exe_dir(); !bin.empty()) {
    tries.push_back(bin / "../share/shields/python/render.py");
    tries.push_back(bin / "../../python/render.py");
  }
  const std::string script = first_found(
      tries,
      [](const fs::path& t) {
        std::error_code ec;
        return fs::is_regular_file(t, ec);
      },
      "render script render.py not found (set SHIELDS_PYTHON_DIR to the folder that holds it)")
      .string();
  const std::string cmd = env_or("SHIELDS_PYTHON", "/usr/bin/python3") + " " + script + " " + args;
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 1;
}

std::string shell_quoted(const fs::path& p) { return "'" + p.string() + "'"; }

// --color spin needs the angular velocities that only frictional runs write.
void require_color(const std::string& color, const trajectory::Frame& f, const std::string& dir) {
  if (color == "spin" && !trajectory::has_spin(f))
    throw Error(fmt::format("--color spin: '{}' has no angular velocities (they are written by "
                            "frictional runs, model.friction > 0, in their trajectory and final "
                            "state)", dir));
}

// --size WIDTHxHEIGHT: positive whole pixels, at most 10000 a side (the image is held in
// memory); checked here, before render.py, and passed as --size=W x H so that a leading '-' is
// never read as an option.
std::string checked_size(const std::string& text) {
  constexpr std::int64_t max_side = 10000;
  const OptionName name{"size", "--size"};
  const auto x = text.find_first_of("xX");
  if (x == std::string::npos) option_error(name, text, "give WIDTHxHEIGHT in pixels, e.g. 1200x800");
  const std::int64_t w = parse_integer_option(text.substr(0, x), name);
  const std::int64_t h = parse_integer_option(text.substr(x + 1), name);
  if (w <= 0 || h <= 0) option_error(name, text, "not positive: give WIDTHxHEIGHT in pixels");
  if (w > max_side || h > max_side)
    option_error(name, text, fmt::format("at most {} pixels a side (the image is held in memory)",
                                         max_side));
  return fmt::format("{}x{}", w, h);
}

}  // namespace

void add_render_command(CLI::App& app) {
  struct Args {
    std::string dir, frame = "last", color = "velocity", out, movie, size;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("render", "draw a run's bed (a frame, or a movie of its trajectory)");
  cmd->add_option("dir", a->dir, "run directory")->required();
  cmd->add_option("--frame", a->frame, "trajectory frame index, or 'last' (default)");
  cmd->add_option("--color", a->color,
                  "colour by: velocity (v_x), phi, or spin (angular velocity, frictional runs)")
      ->check(CLI::IsMember({"velocity", "phi", "spin"}));
  cmd->add_option("--out", a->out, "output PNG");
  cmd->add_option("--movie", a->movie, "output movie (e.g. bed.mp4) of the whole trajectory");
  cmd->add_option("--size", a->size,
                  "image size WIDTHxHEIGHT in pixels (default: the bed to scale, 1200 wide and as "
                  "tall as it needs, or 1200 high for a tall bed)");
  cmd->callback([a] {
    const fs::path dir(a->dir);
    if (!fs::is_directory(dir)) throw Error(fmt::format("'{}' is not a run directory", a->dir));
    if (a->out.empty() && a->movie.empty()) throw Error("render: give --out bed.png or --movie bed.mp4");
    if (!a->out.empty()) check_output_path("--out", a->out);
    if (!a->movie.empty()) check_output_path("--movie", a->movie);
    // Writing into a run directory: hold its lock, as every writer of one does.
    std::vector<std::unique_ptr<RunDirLock>> locks;
    for (const std::string& o : {a->out, a->movie}) {
      const fs::path d = fs::path(o).parent_path().empty() ? fs::path(".") : fs::path(o).parent_path();
      std::error_code ec;
      if (!o.empty() && locks.empty() && fs::exists(d / run_lock_file, ec))
        locks.push_back(std::make_unique<RunDirLock>(d, "shields render"));
    }
    const fs::path tmp = fs::temp_directory_path() / fmt::format("shields_render_{}", ::getpid());
    fs::create_directories(tmp);
    struct RemoveOnExit {  // also when a frame fails to read or render.py fails
      fs::path dir;
      ~RemoveOnExit() {
        std::error_code ec;
        fs::remove_all(dir, ec);
      }
    } remove_tmp{tmp};
    const std::string size = a->size.empty() ? "" : " --size=" + checked_size(a->size);
    int rc = 0;
    if (!a->movie.empty()) {
      const std::size_t n = trajectory::any_frame_count(dir);
      if (n == 0)
        throw Error(fmt::format("--movie: '{}' has no frames render can read: {}", a->dir,
                                trajectory::no_frames_reason(dir)));
      require_color(a->color, trajectory_frame(dir, 0), a->dir);
      fs::create_directories(tmp / "frames");
      fs::create_directories(tmp / "profiles");
      bool profiles = false;
      for (std::size_t k = 0; k < n; ++k) {
        const trajectory::Frame f = trajectory_frame(dir, k);
        trajectory::write_frame_csv(tmp / "frames" / fmt::format("frame_{:08d}.csv", k), f);
        // The profile panel of each frame: the snapshot closest to its time.
        const fs::path p = profile_for(dir, f.time, tmp);
        if (!p.empty())
          fs::rename(p, tmp / "profiles" / fmt::format("frame_{:08d}.csv", k)), profiles = true;
      }
      rc = run_python(fmt::format("--movie {} --frames-dir {} --color {}{}{}", shell_quoted(a->movie),
                                  shell_quoted(tmp / "frames"), a->color, size,
                                  profiles ? " --profiles-dir " + shell_quoted(tmp / "profiles")
                                           : ""));
    }
    if (!a->out.empty()) {
      trajectory::Frame f;
      if (a->frame == "last") {
        const std::size_t n = trajectory::any_frame_count(dir);
        if (n == 0)
          std::fprintf(stderr, "shields render: '%s' has no trajectory frames (%s): drawing its "
                               "final state (final_state.csv)\n",
                       a->dir.c_str(), trajectory::no_frames_reason(dir).c_str());
        f = n ? trajectory_frame(dir, n - 1) : renderable(final_frame(dir), dir);
      } else {
        f = trajectory_frame(dir, parse_frame_index(a->frame, dir));
      }
      require_color(a->color, f, a->dir);
      trajectory::write_frame_csv(tmp / "frame.csv", f);
      const fs::path profile = profile_for(dir, f.time, tmp);
      rc = run_python(fmt::format("{} --color {} --out {}{}{}", shell_quoted(tmp / "frame.csv"), a->color,
                                  shell_quoted(a->out), profile.empty() ? "" : " --profile " + shell_quoted(profile),
                                  size));
    }
    // render.py exits with the statuses of the shields command (2, 5, 6); anything else is a bug.
    if (rc != 0)
      throw Exit{rc == exit_bad_input || rc == exit_io_failure || rc == exit_out_of_memory
                     ? rc
                     : exit_internal_error};
  });
}

}  // namespace shields::cli
