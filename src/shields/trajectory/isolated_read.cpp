#include "shields/trajectory/isolated_read.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <system_error>

#if defined(__unix__) || defined(__APPLE__)
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#define SHIELDS_HAVE_FORK 1
#endif

#include <hdf5.h>

#ifdef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
#include <sanitizer/common_interface_defs.h>
#endif

#include "shields/base/error.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define SHIELDS_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(undefined_behavior_sanitizer)
#define SHIELDS_SANITIZED 1
#endif
#endif

namespace shields::trajectory::detail {

#ifdef SHIELDS_HAVE_FORK
namespace {

// Exit codes of the child.
constexpr int kProbeDone = 0;
constexpr int kProbeError = 97;   // the probe threw shields::Error; its message is on the pipe
constexpr int kProbeFailed = 98;  // any other exception (std::bad_alloc under the limit)

// A size from /proc/self/status ("VmSize", "VmData", "VmPeak"), in bytes; 0 where it is absent.
double process_bytes(const std::string& field) {
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    double kib = 0.0;
    if (key == field + ":" && status >> kib) return kib * 1024.0;
  }
  return 0.0;
}

void lower_soft_limit(int resource, double bytes) {
  rlimit limit{};
  if (bytes <= 0.0 || getrlimit(resource, &limit) != 0) return;
  const auto wanted = static_cast<rlim_t>(bytes);
  if (limit.rlim_max == RLIM_INFINITY || wanted < limit.rlim_max) limit.rlim_cur = wanted;
  setrlimit(resource, &limit);
}

void write_all(int fd, const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = write(fd, text.data() + done, text.size() - done);
    if (n <= 0 && errno != EINTR) return;
    if (n > 0) done += static_cast<std::size_t>(n);
  }
}

[[noreturn]] void run_child(int fd, const std::function<void()>& probe, double budget,
                            double seconds) {
  const double vm_size = process_bytes("VmSize");
  const double vm_data = process_bytes("VmData");
  if (vm_size > 0.0) lower_soft_limit(RLIMIT_AS, vm_size + budget);
  if (vm_data > 0.0) lower_soft_limit(RLIMIT_DATA, vm_data + budget);
  // The caller's handlers stay with the caller: SIGALRM ends the child, and under a fuzzer its
  // crash callback (inherited through fork) must not report the child's limits as findings.
  std::signal(SIGALRM, SIG_DFL);
#ifdef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
  __sanitizer_set_death_callback(nullptr);
#endif
  alarm(static_cast<unsigned>(seconds) + 1u);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // the parent reports; no HDF5-DIAG stacks
  int code = kProbeDone;
  try {
    probe();
  } catch (const Error& error) {
    // libhdf5 turns a failed allocation into an ordinary error ("cannot open ..."): say so when
    // the child came within 64 MiB of its limit.
    const bool exhausted =
        vm_size > 0.0 && process_bytes("VmPeak") > vm_size + budget - 64.0 * (1 << 20);
    write_all(fd, std::string(error.what()) +
                      (exhausted ? fmt::format(" (HDF5 used up the reader's {:.0f} MiB of memory "
                                               "on this file: a corrupt file?)",
                                               budget / (1 << 20))
                                 : std::string()));
    code = kProbeError;
  } catch (...) {
    code = kProbeFailed;
  }
  // _exit: no atexit handlers (libhdf5's would flush files the parent holds open), no stdio flush.
  _exit(code);
}

std::string read_all(int fd) {
  std::string text;
  char buffer[4096];
  for (;;) {
    const ssize_t n = read(fd, buffer, sizeof buffer);
    if (n > 0) {
      text.append(buffer, static_cast<std::size_t>(n));
    } else if (n == 0 || errno != EINTR) {
      return text;
    }
  }
}

}  // namespace

void isolated_read(const std::filesystem::path& path, const std::function<void()>& probe,
                   const IsolationLimits& limits) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  const double budget =
      limits.extra_bytes + limits.bytes_per_file_byte * (ec ? 0.0 : static_cast<double>(size));
  int fds[2];
  if (pipe(fds) != 0) return probe();
  std::fflush(nullptr);  // nothing buffered is written twice
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    return probe();
  }
  if (pid == 0) {
    close(fds[0]);
    run_child(fds[1], probe, budget, limits.seconds);
  }
  close(fds[1]);
  const std::string message = read_all(fds[0]);
  close(fds[0]);
  int status = 0;
  rusage usage{};
  while (wait4(pid, &status, 0, &usage) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == kProbeDone) return;
  if (WIFEXITED(status) && WEXITSTATUS(status) == kProbeError) throw Error(message);
  const bool timed_out = WIFSIGNALED(status) && WTERMSIG(status) == SIGALRM;
  // The child's peak resident size (ru_maxrss: KiB on Linux) tells exhaustion apart from a crash:
  // a sanitizer dies on its own failed mmap when the limit is reached.
  const bool out_of_memory = (WIFEXITED(status) && WEXITSTATUS(status) == kProbeFailed) ||
                             static_cast<double>(usage.ru_maxrss) * 1024.0 > 0.5 * budget;
#ifdef SHIELDS_SANITIZED
  // Any other death of the child (a sanitizer report) is a defect to be seen, not a bad file.
  if (!timed_out && !out_of_memory) std::abort();
#endif
  if (timed_out) {
    throw Error(
        fmt::format("{}: HDF5 did not finish reading the file within {} s (a corrupt "
                    "file?)",
                    path.string(), limits.seconds));
  }
  if (out_of_memory) {
    throw Error(
        fmt::format("{}: HDF5 could not read the file within {:.0f} MiB of memory (a "
                    "corrupt file?)",
                    path.string(), budget / (1u << 20)));
  }
  throw Error(fmt::format("{}: the HDF5 reader {} while reading the file (a corrupt file, or a "
                          "defect in libhdf5?)",
                          path.string(),
                          WIFSIGNALED(status)
                              ? fmt::format("died of signal {} ({})", WTERMSIG(status),
                                            strsignal(WTERMSIG(status)))
                              : fmt::format("ended with exit status {}", WEXITSTATUS(status))));
}

#else

void isolated_read(const std::filesystem::path&, const std::function<void()>& probe,
                   const IsolationLimits&) {
  probe();
}

#endif

}  // namespace shields::trajectory::detail
