// "Did you mean": the closest of a set of names to a misspelt one (unknown parameters, plan keys).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace shields {

// Levenshtein distance: the fewest single-character insertions, deletions and substitutions that
// turn `a` into `b`.
std::size_t edit_distance(std::string_view a, std::string_view b);

// The element of `choices` nearest to `name` by edit distance (the first of equals; "" if none).
std::string closest_name(std::string_view name, const std::vector<std::string>& choices);

}  // namespace shields
