#include "shields/protocols/protocol.hpp"

#include <fmt/format.h>

#include "shields/model/error.hpp"

namespace shields {

const std::vector<ProtocolEntry>& protocol_registry() {
  static const std::vector<ProtocolEntry> entries = {
      {"fixed", make_fixed_protocol},
      {"A", make_protocol_a},
      {"B", make_protocol_b},
  };
  return entries;
}

std::unique_ptr<Protocol> make_protocol(const ParamSet& params, const Model& model) {
  const std::string& name = params.string("run.protocol");
  for (const auto& e : protocol_registry())
    if (name == e.name) return e.make(params, model);
  throw Error(fmt::format("run.protocol = '{}' has no implementation", name));
}

}  // namespace shields
