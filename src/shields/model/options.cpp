#include "shields/model/options.hpp"

#include <charconv>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace shields {

std::string OptionName::text() const {
  if (python == cli || cli.empty()) return std::string(python);
  return fmt::format("{} ({})", python, cli);
}

void option_error(const OptionName& name, std::string_view value, std::string_view requirement) {
  throw OptionError(fmt::format("{} = {}: {}", name.text(), excerpt(value), requirement));
}

std::int64_t parse_integer_option(std::string_view text, const OptionName& name) {
  std::string_view t = text;
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  std::int64_t value = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (ec == std::errc::result_out_of_range)
    option_error(name, text, fmt::format("out of range (at most {})",
                                         std::numeric_limits<std::int64_t>::max()));
  if (t.empty() || ec != std::errc{} || end != t.data() + t.size())
    option_error(name, text, "not an integer");
  return value;
}

double parse_real_option(std::string_view text, const OptionName& name) {
  std::string_view t = text;
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  double value = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (t.empty() || ec != std::errc{} || end != t.data() + t.size() || !std::isfinite(value))
    option_error(name, text, "not a finite number");
  return value;
}

std::int64_t integral_value(double value, const OptionName& name) {
  // 2^63 is the first double past int64.
  if (!std::isfinite(value) || value != std::floor(value) || std::abs(value) >= 9.2233720368547758e18)
    option_error(name, fmt::format("{}", value), "not an integer");
  return static_cast<std::int64_t>(value);
}

std::int64_t check_stop_at_step(std::int64_t step, const OptionName& name) {
  if (step < 1) option_error(name, std::to_string(step), "give a step >= 1");
  return step;
}

double check_max_wall(double seconds, const OptionName& name) {
  if (!(seconds > 0) || !std::isfinite(seconds))
    option_error(name, fmt::format("{}", seconds), "give a positive, finite number of seconds");
  return seconds;
}

std::int64_t check_jobs(std::int64_t jobs, const OptionName& name) {
  if (jobs < 1 || jobs > max_jobs)
    option_error(name, std::to_string(jobs),
                 fmt::format("give between 1 and {} runs at a time (a sweep also starts no more "
                             "than it has runs)",
                             max_jobs));
  return jobs;
}

std::int64_t check_threads(std::int64_t threads, const OptionName& name) {
  if (threads < 1 || threads > max_threads)
    option_error(name, std::to_string(threads),
                 fmt::format("give between 1 and {} threads", max_threads));
  return threads;
}

double check_positive(double value, const OptionName& name) {
  if (!(value > 0) || !std::isfinite(value))
    option_error(name, fmt::format("{}", value), "give a positive, finite number");
  return value;
}

double check_non_negative(double value, const OptionName& name) {
  if (!(value >= 0) || !std::isfinite(value))
    option_error(name, fmt::format("{}", value), "give a finite number >= 0");
  return value;
}

double check_confidence(double level, const OptionName& name) {
  if (!(level >= 0.5 && level <= 0.9999))
    option_error(name, fmt::format("{}", level), "give a confidence from 0.5 to 0.9999");
  return level;
}

void check_distinct_directories(const std::vector<std::filesystem::path>& dirs,
                                const OptionName& name) {
  for (std::size_t i = 0; i < dirs.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) {
      std::error_code a, b;
      const auto ci = std::filesystem::weakly_canonical(dirs[i], a);
      const auto cj = std::filesystem::weakly_canonical(dirs[j], b);
      if ((!a && !b && ci == cj) || dirs[i] == dirs[j])
        option_error(name, dirs[i].string(),
                     fmt::format("the same directory as '{}', given earlier: name each once",
                                 dirs[j].string()));
    }
}

std::int64_t check_operation_interval(std::int64_t every, const OptionName& name) {
  if (every < 1) option_error(name, std::to_string(every), "give a step interval >= 1");
  return every;
}

std::int64_t check_count(std::int64_t value, const OptionName& name) {
  if (value < 0) option_error(name, std::to_string(value), "give a number >= 0");
  return value;
}

}  // namespace shields
