#include "shields/protocols/protocol.hpp"

#include <fmt/format.h>

#include "shields/model/error.hpp"

namespace shields {

std::unique_ptr<Protocol> make_protocol(const ParamSet& params, const Model& model) {
  const std::string& name = params.string("run.protocol");
  if (const ProtocolEntry* e = find_protocol(name)) return e->make(params, model);
  throw Error(fmt::format("run.protocol = '{}' has no implementation", name));
}

}  // namespace shields
