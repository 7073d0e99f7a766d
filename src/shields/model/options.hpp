#pragma once
// One validation layer for the options and arguments that the `shields` command (cli/) and the
// Python module (python/shields/src/) share: both convert and check through these functions, so
// that they accept and refuse the same values with the same messages. Every error is an
// OptionError (a shields::Error: status 2, shields.Error in Python) naming the argument as
// `python_name (--cli-name)`.
#include <cstdint>
#include <filesystem>
#include <vector>
#include <string>
#include <string_view>

#include "shields/base/error.hpp"

namespace shields {

// At most `max` characters of an input echoed into a message ("...(N characters)" after them):
// a 16 MB value is not printed whole.
inline std::string excerpt(std::string_view text, std::size_t max = 60) {
  if (text.size() <= max) return std::string(text);
  return std::string(text.substr(0, max)) + "... (" + std::to_string(text.size()) + " characters)";
}

class OptionError : public Error {
 public:
  using Error::Error;
};

// The largest --jobs (runs at a time on one machine); a sweep also never starts more slots than it
// has runs (README "Failure behaviour").
inline constexpr std::int64_t max_jobs = 1024;
// The most OpenMP threads one run may ask for.
inline constexpr std::int64_t max_threads = 4096;

// An argument's name as both callers spell it: "stop_at_step (--stop-at-step)".
struct OptionName {
  std::string_view python, cli;
  std::string text() const;
};

inline constexpr OptionName opt_stop_at_step{"stop_at_step", "--stop-at-step"};
inline constexpr OptionName opt_max_wall{"max_wall", "--max-wall"};
inline constexpr OptionName opt_jobs{"jobs", "--jobs"};
inline constexpr OptionName opt_threads_per_run{"threads_per_run", "--threads-per-run"};
inline constexpr OptionName opt_progress_interval{"progress_interval", "--progress-interval"};
inline constexpr OptionName opt_log_interval{"log_interval", "--log-interval"};
inline constexpr OptionName opt_confidence{"confidence", "--confidence"};
inline constexpr OptionName opt_dirs{"dirs", "DIR"};

[[noreturn]] void option_error(const OptionName& name, std::string_view value,
                               std::string_view requirement);

// Typed conversions of command-line text: the whole text must be the number ("12", "1e3" for an
// integer is refused), an integer within int64.
std::int64_t parse_integer_option(std::string_view text, const OptionName& name);
double parse_real_option(std::string_view text, const OptionName& name);
// A real that must be an exact integer (a Python float such as 10.0; 10.9 is refused).
std::int64_t integral_value(double value, const OptionName& name);

// Range checks; each returns its value.
std::int64_t check_stop_at_step(std::int64_t step, const OptionName& name = opt_stop_at_step);
double check_max_wall(double seconds, const OptionName& name = opt_max_wall);
std::int64_t check_jobs(std::int64_t jobs, const OptionName& name = opt_jobs);
std::int64_t check_threads(std::int64_t threads, const OptionName& name = opt_threads_per_run);
// A finite value > 0 (a profile's bin height, an interval).
double check_positive(double value, const OptionName& name);
// A finite value >= 0.
double check_non_negative(double value, const OptionName& name);
// A confidence level of an interval: 0.5 to 0.9999 (NaN refused).
double check_confidence(double level, const OptionName& name = opt_confidence);
// Directories named at most once each (the same directory by two spellings included).
void check_distinct_directories(const std::vector<std::filesystem::path>& dirs,
                                const OptionName& name = opt_dirs);
inline constexpr OptionName opt_operation_every{"every", ""};
inline constexpr OptionName opt_schedule{"schedule", ""};
// The step interval of an operation during a run: >= 1.
std::int64_t check_operation_interval(std::int64_t every, const OptionName& name = opt_operation_every);
// A count >= 0 (steps to advance).
std::int64_t check_count(std::int64_t value, const OptionName& name);

}  // namespace shields
