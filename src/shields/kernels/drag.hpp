#pragma once
// The registry of drag laws F_i = B_i (u_i - v_i) factor(s_i, |u_i - v_i|²): one row per law, each
// law one kernel file (interface: kernels/law_list.hpp, plus static constexpr bool linear,
// double factor(int species, double w2) and double hindrance(double phi), the factor of a
// grain in a layer of solid fraction φ of the coupled fluid: F_i = B_i (u - v) factor hindrance). The integrator relaxes velocities exactly for a linear
// law and with a second-order exponential midpoint step otherwise (engine/simulation.hpp).
#include "shields/kernels/drag_dallavalle.hpp"
#include "shields/kernels/drag_linear.hpp"
#include "shields/kernels/law_list.hpp"

namespace shields::kernels {

using DragLaws = LawList<
    LinearDrag,  // docs/model.md §3, the default
    DallavalleDrag>;
using DragLaw = DragLaws::Variant;

}  // namespace shields::kernels
