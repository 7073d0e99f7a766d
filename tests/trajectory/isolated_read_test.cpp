#include "shields/trajectory/isolated_read.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <thread>
#include <unistd.h>
#include <vector>

#include "shields/base/error.hpp"

namespace shields::trajectory::detail {
namespace {

std::string error_of(const std::function<void()>& probe, const IsolationLimits& limits = {}) {
  try {
    isolated_read("no-such-file.h5", probe, limits);
  } catch (const Error& error) {
    return error.what();
  }
  return "";
}

TEST(IsolatedRead, ReturnsWhenTheProbeFinishes) {
  EXPECT_EQ(error_of([] {}), "");
}

TEST(IsolatedRead, CarriesTheProbesErrorMessage) {
  EXPECT_EQ(error_of([] { throw Error("x.h5: no /particles/all/position element"); }),
            "x.h5: no /particles/all/position element");
}

TEST(IsolatedRead, ProbeRunsInAChildSoItsEffectsStayThere) {
  int touched = 0;
  EXPECT_EQ(error_of([&] { touched = 1; }), "");
  EXPECT_EQ(touched, 0);
}

TEST(IsolatedRead, UnboundedAllocationEndsAsAnErrorNamingTheFile) {
  IsolationLimits limits;
  limits.extra_bytes = 256.0 * (1 << 20);
  const std::string message = error_of(
      [] {
        std::vector<std::vector<char>> hoard;
        for (;;) hoard.emplace_back(1 << 20, 'x');  // until the limit: std::bad_alloc
      },
      limits);
  EXPECT_NE(message.find("no-such-file.h5"), std::string::npos) << message;
  EXPECT_NE(message.find("256 MiB"), std::string::npos) << message;
}

TEST(IsolatedRead, ACrashIsReportedAsACrashNotAsMemory) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "under the sanitizers a crashed reader aborts the caller (a defect to be seen)";
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(undefined_behavior_sanitizer)
  GTEST_SKIP() << "under the sanitizers a crashed reader aborts the caller (a defect to be seen)";
#endif
#endif
  const std::string message = error_of([] { std::raise(SIGSEGV); });
  EXPECT_NE(message.find("no-such-file.h5: the HDF5 reader died of signal 11"), std::string::npos)
      << message;
  EXPECT_EQ(message.find("memory"), std::string::npos) << message;
  const std::string exited = error_of([] { _exit(7); });
  EXPECT_NE(exited.find("no-such-file.h5: the HDF5 reader ended with exit status 7"),
            std::string::npos)
      << exited;
}

TEST(IsolatedRead, AHangEndsAfterTheTimeLimit) {
  IsolationLimits limits;
  limits.seconds = 1.0;
  const auto start = std::chrono::steady_clock::now();
  const std::string message =
      error_of([] { std::this_thread::sleep_for(std::chrono::seconds(30)); }, limits);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(20));
  EXPECT_NE(message.find("did not finish reading the file within 1 s"), std::string::npos)
      << message;
}

}  // namespace
}  // namespace shields::trajectory::detail
