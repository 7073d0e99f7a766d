#pragma once
// Helpers of the hostile-input regression tests (label `reliability`).
#include <filesystem>
#include <string>

#include "../support/support.hpp"
#include "shields/base/error.hpp"

namespace shields::test {

// A small fixed-Θ configuration that runs in well under a second.
inline const char* small_config =
    "[system]\nn = 40\nwidth = 10.0\n[model]\ntheta = 0.3\n[run]\nt_max = 2.0\n";

inline std::filesystem::path write_config(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() /
                 ("shields_rel_" + name + "_" + std::to_string(::getpid()) + ".toml");
  write_text(p, text);
  return p;
}

// The message of the shields::Error that f() throws ("" if none).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

inline bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

}  // namespace shields::test
