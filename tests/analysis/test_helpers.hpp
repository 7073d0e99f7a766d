#pragma once
// Shared helpers for the analysis tests.
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace shields::analysis::testing {

// The message of the std::invalid_argument thrown by f, or "<no invalid_argument>".
template <class F>
std::string invalid_argument_message(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "<no invalid_argument>";
}

// EXPECT that f throws std::invalid_argument whose message contains `fragment`.
#define EXPECT_INVALID_ARGUMENT(statement, fragment)                                        \
  do {                                                                                      \
    const std::string msg_ =                                                                \
        ::shields::analysis::testing::invalid_argument_message([&] { (void)(statement); }); \
    EXPECT_NE(msg_.find(fragment), std::string::npos) << "message: " << msg_;               \
  } while (0)

// A seeded GSL generator for synthetic data (same stream on every platform).
class TestRng {
 public:
  explicit TestRng(unsigned long seed) : r_(gsl_rng_alloc(gsl_rng_mt19937)) {
    gsl_rng_set(r_, seed);
  }
  ~TestRng() { gsl_rng_free(r_); }
  TestRng(const TestRng&) = delete;
  TestRng& operator=(const TestRng&) = delete;
  double gaussian(double sigma) { return gsl_ran_gaussian(r_, sigma); }
  double uniform() { return gsl_rng_uniform(r_); }

 private:
  gsl_rng* r_;
};

// The rows of a CSV table written by `shields analyze`, keyed by its header (quoted fields kept
// whole).
inline std::vector<std::map<std::string, std::string>> read_rows(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  auto split = [](const std::string& s) {
    std::vector<std::string> f;
    std::string cur;
    bool q = false;
    for (char c : s) {
      if (c == '"') q = !q;
      else if (c == ',' && !q) f.push_back(cur), cur.clear();
      else cur += c;
    }
    f.push_back(cur);
    return f;
  };
  auto head = split(line);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    auto f = split(line);
    std::map<std::string, std::string> r;
    for (std::size_t i = 0; i < head.size() && i < f.size(); ++i) r[head[i]] = f[i];
    rows.push_back(r);
  }
  return rows;
}

}  // namespace shields::analysis::testing
