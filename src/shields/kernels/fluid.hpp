#pragma once
// The registry of fluid-velocity profiles u_x = v0 f(φ) (docs/model.md §3): one row per law, each law
// one kernel file (interface: kernels/law_list.hpp, plus double operator()(double phi) and
// bool needs_phi()), or the coupled fluid column (static constexpr bool coupled, no f: the engine
// solves engine/fluid_column.hpp). The choice parameter model.fluid_profile lists the names in this
// order.
#include "shields/kernels/fluid_exponential.hpp"
#include "shields/kernels/fluid_mixing_length.hpp"
#include "shields/kernels/fluid_smooth_step.hpp"
#include "shields/kernels/law_list.hpp"

namespace shields::kernels {

using FluidProfiles = LawList<
    ExponentialProfile,  // docs/model.md §3, the default
    SmoothStepProfile,
    MixingLengthProfile>;
using FluidProfile = FluidProfiles::Variant;

}  // namespace shields::kernels
