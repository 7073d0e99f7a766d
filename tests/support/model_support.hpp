#pragma once
// Helpers shared by the tests of every layer from the model up (tests/support/support.hpp adds the
// engine's): parameters and models, files, running the shields binary.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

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
