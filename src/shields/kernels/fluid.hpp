#pragma once
// Fluid-velocity profile laws u_x = v0 f(phi) (MODEL.md §3), kept as a registry so that new laws are
// one enum value, one table row and one case below.
#include <cmath>
#include <string_view>
#include <vector>

namespace shields::kernels {

enum class FluidProfile { Exponential };

struct FluidProfileEntry {
  std::string_view name;
  FluidProfile kind;
  std::string_view doc;
};

inline const std::vector<FluidProfileEntry>& fluid_profile_registry() {
  static const std::vector<FluidProfileEntry> table = {
      {"exponential", FluidProfile::Exponential, "f(phi) = exp(-b (phi - 0.5)) (MODEL.md §3)"},
  };
  return table;
}

// f(phi) for a law; `b` is the profile steepness.
template <FluidProfile Law>
inline double fluid_profile(double phi, double b) {
  if constexpr (Law == FluidProfile::Exponential) return std::exp(-b * (phi - 0.5));
}

inline double fluid_profile(FluidProfile law, double phi, double b) {
  switch (law) {
    case FluidProfile::Exponential: return fluid_profile<FluidProfile::Exponential>(phi, b);
  }
  return 0.0;
}

// Whether the law depends on phi at all for this b (if not, phi need not be computed every step).
inline bool fluid_profile_needs_phi(FluidProfile law, double b) {
  switch (law) {
    case FluidProfile::Exponential: return b != 0.0;
  }
  return true;
}

}  // namespace shields::kernels
