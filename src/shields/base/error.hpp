#pragma once
#include <cmath>
#include <initializer_list>
#include <stdexcept>
#include <string>

namespace shields {

// A user-facing error: bad input, unreadable file, corrupted checkpoint. The CLI prints the message
// and exits with status 2; nothing already written is touched.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An input/output failure of the system rather than of the input: a full disk, a missing
// permission, a directory where a file belongs. The CLI exits with status 5 (exit_io_failure);
// temporary files are removed, files already complete are left as they were.
class IoError : public Error {
 public:
  using Error::Error;
};

// The simulation produced a non-finite or runaway value (exit status 4, exit_numerical). No result
// file is ever written with NaN or inf in it: the writers check, and throw this instead.
class NumericalError : public Error {
 public:
  using Error::Error;
};

// Throws NumericalError unless every value is finite; what() names the file and row (called
// only on failure).
template <class What>
void require_finite(std::initializer_list<double> values, What&& what) {
  for (double v : values)
    if (!std::isfinite(v))
      throw NumericalError(std::string(what()) + " would hold " + (std::isnan(v) ? "nan" : "inf") +
                           ": numerical blow-up (refusing to write a non-finite result); reduce "
                           "run.dt_fraction or check the parameters");
}

// Exit statuses of the `shields` command (README "Failure behaviour").
inline constexpr int exit_ok = 0;
inline constexpr int exit_internal_error = 1;  // a bug: an unexpected exception
inline constexpr int exit_bad_input = 2;
inline constexpr int exit_interrupted = 3;  // a checkpoint was written; --resume continues
inline constexpr int exit_numerical = 4;
inline constexpr int exit_io_failure = 5;
inline constexpr int exit_out_of_memory = 6;
// A child process that could not be started (the shell's convention).
inline constexpr int exit_cannot_execute = 127;
// Stopped by signal `sig` (SIGINT, SIGTERM, SIGHUP) after writing a checkpoint: the shell's 128 + N.
inline constexpr int exit_signalled(int sig) { return 128 + sig; }

}  // namespace shields
