#include "shields/run/protocol.hpp"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>

#include "shields/base/error.hpp"

namespace shields {

void Protocol::end(std::string status) {
  const ProtocolEntry* e = find_protocol(name());
  const std::vector<std::string> allowed = e ? statuses_of(*e) : std::vector<std::string>{};
  if (std::find(allowed.begin(), allowed.end(), status) == allowed.end())
    throw std::logic_error(fmt::format("protocol {} ends with status '{}', which its registry row "
                                       "(model/protocol_table.hpp) does not list",
                                       name(), status));
  ended_ = true;
  status_ = std::move(status);
}

std::unique_ptr<Protocol> make_protocol(const ParamSet& params, const Model& model) {
  const std::string& name = params.string("run.protocol");
  if (const ProtocolFactory make = find_factory(name)) return make(params, model);
  throw Error(fmt::format("run.protocol = '{}' has no implementation", name));
}

}  // namespace shields
