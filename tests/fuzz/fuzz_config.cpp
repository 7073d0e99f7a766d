// The configuration parser: the input is a TOML file; its lines are also tried as --set
// assignments, and a parsed configuration must survive its own round trip.
#include <cstdint>
#include <sstream>
#include <string>

#include "fuzz_support.hpp"
#include "shields/base/error.hpp"
#include "shields/model/model.hpp"
#include "shields/model/params.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(shields::fuzz::as_text(data, size));
  try {
    shields::ParamSet p = shields::ParamSet::from_toml_string(text, "fuzz.toml");
    const shields::ParamSet again = shields::ParamSet::from_toml_string(p.to_toml(), "again.toml");
    if (!(again == p)) __builtin_trap();  // to_toml must read back to the same configuration
    shields::Model::from_params(p);
  } catch (const shields::Error&) {
  }
  std::istringstream lines(text);
  std::string line;
  shields::ParamSet p;
  while (std::getline(lines, line)) {
    try {
      p.set_from_assignment(line);
    } catch (const shields::Error&) {
    }
  }
  return 0;
}
