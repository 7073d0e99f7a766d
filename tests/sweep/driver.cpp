// With SHIELDS_SWEEP_TEST_DRIVER set (a JSON object: plan, out, jobs, executable, mpi), test_sweep
// is not a test program but a sweep driver: a global test environment, set up after main() has
// started and before any test runs, runs shields::sweep::run_sweep and ends the process. The tests use this to run a sweep as a separate process they can SIGKILL, and
// under mpirun, with the library under test (independent of the CLI wiring in main.cpp).
#include <cstdio>
#include <cstdlib>
#include <exception>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "shields/base/error.hpp"
#include "shields/sweep/sweep.hpp"

namespace {

int driver_exit_code() {
  const char* spec = std::getenv("SHIELDS_SWEEP_TEST_DRIVER");
  if (!spec || !*spec) return -1;
  int code = 1;
  try {
    auto j = nlohmann::json::parse(spec);
    shields::sweep::SweepOptions opt;
    opt.plan = j.at("plan").get<std::string>();
    opt.out = j.at("out").get<std::string>();
    opt.jobs = j.value("jobs", 0);
    opt.executable = j.at("executable").get<std::string>();
    opt.quiet = j.value("quiet", false);
    opt.progress_interval = 0;
    const std::string mpi = j.value("mpi", "auto");
    opt.mpi = mpi == "off" ? shields::sweep::MpiMode::Off : shields::sweep::MpiMode::Auto;
    opt.command_line = "test_sweep driver";
    code = shields::sweep::run_sweep(opt);
  } catch (const shields::Error& e) {
    std::fprintf(stderr, "shields: error: %s\n", e.what());
    code = 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "shields: internal error: %s\n", e.what());
    code = 1;
  }
  std::fflush(nullptr);
  std::_Exit(code);
}

class DriverEnvironment : public ::testing::Environment {
 public:
  void SetUp() override { driver_exit_code(); }
};

[[maybe_unused]] ::testing::Environment* const driver_environment =
    ::testing::AddGlobalTestEnvironment(new DriverEnvironment);

}  // namespace
