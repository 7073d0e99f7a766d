#pragma once
// The engine's one neighbour loop, and the sinks through which a pass writes to grain j.
//
// for_each_row(src, i0, i1, pass) walks rows [i0, i1) of a half neighbour list (each pair once,
// j > i) and, for every pair, builds its geometry (minimum image in x: engine/periodic.hpp, or the
// other image where a narrow bed lists it: engine/neighbors.hpp) and
// calls pass.pair(geometry); pass.begin_row(i, s_i) and pass.end_row(i) bracket each row. Row i
// is the last row that touches grain i (later rows only reach j > their own index), so end_row
// can finalise grain i. Every pass of the engine runs on it: forces and φ (ForcePass, serial and
// threaded), the potential energy, the grain force moments and φ on demand (simulation.cpp).
//
// Execution policies. Serial: one call over [0, n) with a DirectSink; every row is final at its
// end_row. Threaded (deterministic OpenMP): the rows are cut into contiguous blocks; each block
// runs the same loop with a SpillSink that sends contributions to grains of later blocks to a
// private spill buffer, and defers finalising its rows that may still receive earlier blocks'
// spill (those below defer_end); after a barrier the spill is added in block order and the
// deferred rows finalised. The sums' order depends on n, the list and the thread count only.
//
// A pair law (kernels/contact.hpp, kernels/lens_phi.hpp) is an evaluator
//   template <class Sink> int operator()(const kernels::PairGeometry& g, kernels::GrainSums& on_i,
//                                        Sink& out) const;
// that adds its contribution to grain i to on_i, sends grain j's through out.add_force(j, fx, fy)
// / out.add_phi(j, a) / out.add_torque(j, t) (forces on i and j need not be opposite in torque),
// and returns the number of contacts it counts. To add one (e.g. a tangential spring with
// history): write the evaluator in kernels/ (it may hold pointers to velocities, angular
// velocities and a per-contact history store, indexed by g.slot, the pair's position in the
// current list, or by the grains' ids), and add it to the law list of the ForcePass the engine
// builds in Simulation::with_force_pass (simulation.cpp). GrainSums carries the row's torque, and
// the sinks already route torques (to `tq` when it is not null).
#include <cstddef>
#include <cstdint>
#include <tuple>

#include "shields/engine/periodic.hpp"
#include "shields/kernels/pair.hpp"

namespace shields {

// Positions, species and half list a loop runs over.
struct PairSource {
  const double* x;
  const double* y;
  const std::uint8_t* species;
  const std::uint32_t* start;      // row i: neighbours nb[start[i] .. start[i+1])
  const std::uint32_t* neighbors;
  double width, inv_width;
  // Image of each entry (NeighborList::images(): 1 the other image) on a narrow bed; null: every
  // entry is the minimum image.
  const std::uint8_t* image = nullptr;
};

namespace detail {
template <bool Images, class Pass>
inline void rows(const PairSource& src, std::size_t i0, std::size_t i1, Pass& pass) {
  for (std::size_t i = i0; i < i1; ++i) {
    const double xi = src.x[i], yi = src.y[i];
    const int si = src.species[i];
    pass.begin_row(i, si);
    for (std::uint32_t k = src.start[i]; k < src.start[i + 1]; ++k) {
      const std::uint32_t j = src.neighbors[k];
      const int sj = src.species[j];
      double dx = min_image(xi - src.x[j], src.width, src.inv_width);
      if constexpr (Images)
        if (src.image[k]) dx = other_image(dx, src.width);
      const double dy = yi - src.y[j];
      pass.pair(kernels::PairGeometry{i, j, k, si, sj, si * 2 + sj, dx, dy, dx * dx + dy * dy});
    }
    pass.end_row(i);
  }
}
}  // namespace detail

template <class Pass>
inline void for_each_row(const PairSource& src, std::size_t i0, std::size_t i1, Pass& pass) {
  if (src.image) detail::rows<true>(src, i0, i1, pass);
  else detail::rows<false>(src, i0, i1, pass);
}

// Per-grain accumulators a pass writes to.
struct GrainArrays {
  double* fx = nullptr;
  double* fy = nullptr;
  double* phi = nullptr;
  double* tq = nullptr;  // torques, for laws with rotation
};

// Serial policy: contributions to j go straight to the grain arrays.
struct DirectSink {
  GrainArrays a;
  void add_force(std::size_t j, double gx, double gy) {
    a.fx[j] += gx;
    a.fy[j] += gy;
  }
  void add_phi(std::size_t j, double v) { a.phi[j] += v; }
  void add_torque(std::size_t j, double t) { a.tq[j] += t; }
};

// Threaded policy: contributions to grains of later blocks (j >= own_end) go to this block's
// spill buffer, indexed j - own_end.
struct SpillSink {
  GrainArrays a, spill;
  std::size_t own_end;
  void add_force(std::size_t j, double gx, double gy) {
    if (j < own_end) {
      a.fx[j] += gx;
      a.fy[j] += gy;
    } else {
      spill.fx[j - own_end] += gx;
      spill.fy[j - own_end] += gy;
    }
  }
  void add_phi(std::size_t j, double v) {
    if (j < own_end) a.phi[j] += v;
    else spill.phi[j - own_end] += v;
  }
  void add_torque(std::size_t j, double t) {
    if (j < own_end) a.tq[j] += t;
    else spill.tq[j - own_end] += t;
  }
};

// The force pass: the pair laws in turn on every pair, the row sums added to grain i at the end
// of its row, then (unless i < defer_end, see SpillSink) the per-grain operators (`finish`: wall,
// gravity, φ normalisation).
template <class Sink, class Finish, class... Laws>
struct ForcePass {
  static constexpr bool with_phi = Finish::with_phi;
  Sink out;
  const Finish& finish;
  std::size_t defer_end;
  std::tuple<const Laws&...> laws;
  kernels::GrainSums sum{};
  std::int64_t contacts = 0;

  ForcePass(Sink sink, const Finish& f, std::size_t defer, const Laws&... l)
      : out(sink), finish(f), defer_end(defer), laws(l...) {}
  void begin_row(std::size_t, int) { sum = kernels::GrainSums{}; }
  void pair(const kernels::PairGeometry& g) {
    std::apply([&](const auto&... law) { contacts += (law(g, sum, out) + ...); }, laws);
  }
  void end_row(std::size_t i) {
    out.a.fx[i] += sum.fx;
    out.a.fy[i] += sum.fy;
    if (out.a.tq) out.a.tq[i] += sum.torque;
    if constexpr (with_phi) out.a.phi[i] += sum.phi;
    if (i >= defer_end) contacts += finish(i);
  }
};

}  // namespace shields
