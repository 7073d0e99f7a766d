#pragma once
// Helpers shared by the tests: building small systems, running the shields binary.
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "shields/engine/placement.hpp"
#include "shields/engine/simulation.hpp"
#include "shields/model/model.hpp"
#include "shields/model/params.hpp"

namespace shields::test {

// The model's size ratio D_l / D_s: the parameter table's default of system.size_ratio. Tests
// that mean "the large grain" take its diameter from here, never from a literal.
inline double default_size_ratio() { return ParamSet().real("system.size_ratio"); }

inline ParamSet params_with(std::initializer_list<std::string> assignments) {
  ParamSet p;
  for (const auto& a : assignments) p.set_from_assignment(a);
  return p;
}

inline Model model_with(std::initializer_list<std::string> assignments) {
  return Model::from_params(params_with(assignments));
}

inline State make_state(double width, std::initializer_list<std::array<double, 5>> grains) {
  // each grain: {x, y, vx, vy, species}
  State s;
  s.width = width;
  for (const auto& g : grains) {
    const std::size_t i = s.size();
    s.resize(i + 1);
    s.x[i] = g[0];
    s.y[i] = g[1];
    s.vx[i] = g[2];
    s.vy[i] = g[3];
    s.species[i] = static_cast<std::uint8_t>(g[4]);
    s.id[i] = static_cast<std::int64_t>(i);
  }
  return s;
}

// A bed settled from random placement: `steps` steps at Θ = 0.
inline State settled_bed(const Model& model, std::int64_t steps) {
  Simulation sim(model, random_placement(model));
  for (std::int64_t k = 0; k < steps; ++k) sim.step();
  return sim.state();
}

// Mean φ_i of the bulk of a bed: grains more than `margin` above the wall and below the top grain.
// Returns {mean, count}.
inline std::pair<double, int> bulk_phi(const State& s, const std::vector<double>& phi,
                                       double margin = 4.0) {
  double ymax = 0;
  for (double y : s.y) ymax = std::max(ymax, y);
  double sum = 0;
  int count = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.y[i] > margin && s.y[i] < ymax - margin) sum += phi[i], ++count;
  return {count ? sum / count : 0.0, count};
}

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

inline void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

// Runs `shields ARGS`, stderr to a file; returns the exit status. `env` ("NAME=value ") is put
// before the command, so the variables are set for it alone.
inline int shields_cli(const std::string& args, std::string* stderr_text = nullptr,
                       const std::string& env = "") {
  const auto err = std::filesystem::temp_directory_path() /
                   ("shields_test_stderr_" + std::to_string(::getpid()));
  const std::string cmd = env + std::string(SHIELDS_BINARY) + " " + args + " 2>" + err.string();
  const int rc = std::system(cmd.c_str());
  if (stderr_text) *stderr_text = read_text(err);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// A TOML configuration `text` written to the temp directory as shields_<prefix>_<name>.toml.
inline std::filesystem::path config_file(const std::string& prefix, const std::string& name,
                                         const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / ("shields_" + prefix + "_" + name + ".toml");
  write_text(p, text);
  return p;
}

inline std::filesystem::path fresh_dir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("shields_test_" + name + "_" +
                                                     std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d;
}

}  // namespace shields::test
