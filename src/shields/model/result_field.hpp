#pragma once
// One field of summary.json (model/result_schema.hpp): the common fields are listed there, a
// protocol's own results in its row of model/protocol_table.hpp.
#include <string>

namespace shields {

struct ResultField {
  std::string path;       // in summary.json, '.'-separated: "results.t_stop"
  std::string type;       // TEXT, INTEGER, REAL, or JSON (an array or object)
  std::string unit;       // "tau_s", "D_s", "1", "-" (none), ...
  std::string protocols;  // which protocols fill it: "all", "A", "B", "A, B"
  std::string column;     // its column in the catalog's `runs` table ("": none)
  std::string meaning;
  bool deterministic = true;  // the same run gives the same value (false: timings)
  // Only in the summaries of runs that set it (a run without it has no such key): what Python
  // operations did to a run and logged with it (docs/python.md).
  bool optional = false;
};

}  // namespace shields
