#pragma once
// The factory of each protocol of model/protocol_table.hpp, in the table's order (checked below);
// each is defined in its file, protocol_<name>.cpp. A new protocol: a row there, a factory here.
#include <array>
#include <memory>
#include <string>
#include <string_view>

#include "shields/model/protocol_table.hpp"

namespace shields {

class Protocol;
class ParamSet;
struct Model;

using ProtocolFactory = std::unique_ptr<Protocol> (*)(const ParamSet&, const Model&);

// Every protocol's factory (one per file).
std::unique_ptr<Protocol> make_fixed_protocol(const ParamSet& params, const Model& model);
std::unique_ptr<Protocol> make_protocol_a(const ParamSet& params, const Model& model);
std::unique_ptr<Protocol> make_protocol_b(const ParamSet& params, const Model& model);
std::unique_ptr<Protocol> make_schedule_protocol(const ParamSet& params, const Model& model);

struct ProtocolFactoryEntry {
  const char* name;
  ProtocolFactory make;
};

inline constexpr std::array protocol_factories{
    ProtocolFactoryEntry{"fixed", make_fixed_protocol},
    ProtocolFactoryEntry{"A", make_protocol_a},
    ProtocolFactoryEntry{"B", make_protocol_b},
    ProtocolFactoryEntry{"schedule", make_schedule_protocol},
};

// One factory per row of the table, in its order.
constexpr bool factories_match_table() {
  if (protocol_factories.size() != protocol_registry.size()) return false;
  for (std::size_t k = 0; k < protocol_factories.size(); ++k)
    if (std::string_view(protocol_factories[k].name) != std::string_view(protocol_registry[k].name))
      return false;
  return true;
}
static_assert(factories_match_table(),
              "run/registry.hpp: one factory per row of model/protocol_table.hpp, in order");

// The factory of the protocol named `name`, or nullptr.
inline ProtocolFactory find_factory(const std::string& name) {
  for (const auto& f : protocol_factories)
    if (name == f.name) return f.make;
  return nullptr;
}

}  // namespace shields
