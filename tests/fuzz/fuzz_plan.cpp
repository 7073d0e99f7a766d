// The sweep-plan parser and, for plans small enough to be worth it, their expansion.
#include <cstdint>

#include "fuzz_support.hpp"
#include "shields/base/error.hpp"
#include "shields/sweep/plan.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto plan = shields::sweep::parse_plan(shields::fuzz::as_text(data, size),
                                                 shields::fuzz::scratch("plan.toml"));
    double runs = static_cast<double>(plan.replicas) * static_cast<double>(plan.chain.size());
    for (const auto& a : plan.axes) runs *= static_cast<double>(a.values.size());
    if (runs <= 2000) {
      const auto expanded = shields::sweep::expand_plan(plan);
      shields::sweep::format_plan_table(plan, expanded);
      shields::sweep::format_plan_json(plan, expanded);
    }
  } catch (const shields::Error&) {
  }
  return 0;
}
