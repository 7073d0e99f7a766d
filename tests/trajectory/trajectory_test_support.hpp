#pragma once
// Shared helpers for the trajectory tests: scratch directories, synthetic frames, and running
// short Python checks with the system interpreter (h5py, xml.etree, matplotlib).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "shields/trajectory/frame.hpp"

namespace shields::trajectory::testing {

// A fresh directory under the system temp dir, removed at the end of the test.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            (std::string("shields-traj-") + info->test_suite_name() + "-" + info->name() + "-" +
             std::to_string(std::random_device{}()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// n grains with full-mantissa pseudo-random values; `seed` varies them from frame to frame.
inline Frame synthetic_frame(std::size_t n, std::uint64_t seed, bool with_forces = false) {
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Frame frame;
  frame.width = 12.345678901234567;
  frame.step = static_cast<std::int64_t>(seed) * 10;
  frame.time = 0.1 * static_cast<double>(seed) + 1.0 / 3.0;
  frame.theta = 0.05 + unit(random) / 7.0;
  for (std::size_t i = 0; i < n; ++i) {
    frame.id.push_back(static_cast<std::int64_t>((i * 7) % n));  // a permutation of 0..n-1
    frame.diameter.push_back(i % 2 == 0 ? 1.0 : 1.4);
    frame.x.push_back(unit(random) * frame.width);
    frame.y.push_back(0.5 + unit(random) * 9.0);
    frame.vx.push_back(unit(random) * 2.0 - 0.5);
    frame.vy.push_back((unit(random) - 0.5) * 1e-3);
    frame.phi.push_back(0.069 + unit(random) * 0.8);
    if (with_forces) {
      frame.fx.push_back((unit(random) - 0.5) * 100.0);
      frame.fy.push_back((unit(random) - 0.5) * 100.0);
    }
  }
  frame.x[0] = 0.0;  // both ends of [0, W)
  frame.x[1] = std::nextafter(frame.width, 0.0);
  return frame;
}

struct CommandResult {
  int status = -1;
  std::string output;  // stdout and stderr together
};

inline CommandResult run_command(const std::string& command) {
  CommandResult result;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return result;
  char buffer[4096];
  std::size_t count = 0;
  while ((count = std::fread(buffer, 1, sizeof buffer, pipe)) > 0)
    result.output.append(buffer, count);
  result.status = ::pclose(pipe);
  return result;
}

// Single-quoted for the shell (built by appending: GCC 12 warns falsely on "'" + string).
inline std::string quoted(const std::filesystem::path& path) {
  std::string text(1, '\'');
  text += path.string();
  text += '\'';
  return text;
}

// Writes `script` into `dir` and runs it with SHIELDS_PYTHON and the given arguments.
// `environment` is prepended to the command line ("NAME=value ...").
inline CommandResult run_python(const ScratchDir& dir, const std::string& script,
                                const std::string& arguments, const std::string& environment = "") {
  const auto script_path = dir / "check.py";
  std::ofstream(script_path) << script;
  return run_command(environment + " MPLCONFIGDIR=" + quoted(dir.path()) + " " SHIELDS_PYTHON " " +
                     quoted(script_path) + " " + arguments);
}

// Output lines "key v1 v2 ..." as a map key -> fields (a repeated key keeps the last line).
inline std::map<std::string, std::vector<std::string>> parse_keyed_lines(const std::string& text) {
  std::map<std::string, std::vector<std::string>> table;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream fields(line);
    std::string key, field;
    fields >> key;
    std::vector<std::string> values;
    while (fields >> field) values.push_back(field);
    if (!key.empty()) table[key] = values;
  }
  return table;
}

// Python's float.hex() text back to the exact double.
inline double from_hex(const std::string& text) {
  return std::strtod(text.c_str(), nullptr);
}

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// Expects `call` to throw a std::runtime_error whose message contains `needle`.
template <class Call>
void expect_error_containing(Call call, const std::string& needle) {
  try {
    call();
    ADD_FAILURE() << "no exception; expected one containing '" << needle << "'";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find(needle), std::string::npos)
        << "message: " << error.what() << "\nexpected to contain: " << needle;
  }
}

}  // namespace shields::trajectory::testing
