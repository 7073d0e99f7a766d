#pragma once
// The engine's one neighbour loop, and the sinks through which a pass writes to grain j.
//
// for_each_row(src, i0, i1, pass) walks rows [i0, i1) of a half neighbour list (each pair once,
// j > i) and, for every pair, builds its geometry (minimum image in x: engine/periodic.hpp, or the
// other image where a narrow bed lists it: engine/neighbors.hpp) and
// calls pass.pair(geometry); pass.begin_row(i, s_i) and pass.end_row(i) bracket each row. Row i
// is the last row that touches grain i (later rows only reach j > their own index), so end_row
// can finalise grain i. Every pass of the engine runs on it: forces and φ (ForcePass, serial and
// threaded), the potential energy, the grain force moments and φ on demand (below).
//
// Execution policies. Serial: one call over [0, n) with a DirectSink; every row is final at its
// end_row. Threaded (deterministic OpenMP): the rows are cut into contiguous blocks; each block
// runs the same loop with a SpillSink that sends contributions to grains of later blocks to a
// private spill buffer, and defers finalising its rows that may still receive earlier blocks'
// spill (those below defer_end); after a barrier the spill is added in block order and the
// deferred rows finalised. The sums' order depends on n, the list and the thread count only.
//
// A pair law (kernels/pair.hpp: the contract; kernels/contact.hpp, lens_phi.hpp,
// tangential_contact.hpp, cohesion.hpp) returns one contribution per pair: force on i, torques on
// i and j, energy, lens areas, contact point. The passes below consume it, each for what it needs:
// ForcePass (forces, torques and φ of a step, through a sink), EnergyPass, MomentPass (force
// moments) and PhiPass (φ on demand). A pass runs the laws of a type list in turn on each pair;
// which laws a model runs is chosen in engine/simulation_passes.hpp. Each law may also have a part
// on each grain alone (the wall, gravity), which the per-grain operators `finish` / `terms` of the
// passes add at the end of a row.
#include <array>
#include <cstddef>
#include <cstdint>
#include <tuple>
#include <type_traits>
#include <utility>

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
  static constexpr unsigned need = kernels::kForce | kernels::kPhi | kernels::kAdvance;
  Sink out;
  const Finish& finish;
  std::size_t defer_end;
  std::tuple<Laws...> laws;
  kernels::GrainSums sum{};
  std::int64_t contacts = 0;

  ForcePass(Sink sink, const Finish& f, std::size_t defer, std::tuple<Laws...> l)
      : out(sink), finish(f), defer_end(defer), laws(std::move(l)) {}
  void begin_row(std::size_t, int) { sum = kernels::GrainSums{}; }
  void pair(const kernels::PairGeometry& g) {
    std::apply([&](const auto&... law) { (add(law, g), ...); }, laws);
  }
  template <class L>
  void add(const L& law, const kernels::PairGeometry& g) {
    kernels::PairTerms t;
    if (!law.template evaluate<need>(g, t)) return;
    if constexpr ((L::provides & kernels::kForce) != 0) {
      sum.fx += t.fx;
      sum.fy += t.fy;
      out.add_force(g.j, -t.fx, -t.fy);
    }
    if constexpr ((L::provides & kernels::kTorque) != 0) {
      sum.torque += t.torque_i;
      out.add_torque(g.j, t.torque_j);
    }
    if constexpr ((L::provides & kernels::kPhi) != 0) {
      sum.phi += t.phi_i;
      out.add_phi(g.j, t.phi_j);
    }
    if constexpr ((L::provides & kernels::kContact) != 0) ++contacts;
  }
  void end_row(std::size_t i) {
    out.a.fx[i] += sum.fx;
    out.a.fy[i] += sum.fy;
    if (out.a.tq) out.a.tq[i] += sum.torque;
    if constexpr (with_phi) out.a.phi[i] += sum.phi;
    if (i >= defer_end) contacts += finish(i);
  }
};

// The potential energy: each law's pair energies and its per-grain part (terms.energy<L>: the
// wall, gravity) summed apart, law by law in the list's order, then added up in that order.
template <class Terms, class... Laws>
struct EnergyPass {
  const Terms& terms;
  std::tuple<Laws...> laws;
  double u[sizeof...(Laws)] = {};

  void begin_row(std::size_t, int) {}
  void pair(const kernels::PairGeometry& g) {
    each([&](const auto& law, double& acc) {
      using L = std::decay_t<decltype(law)>;
      if constexpr ((L::provides & kernels::kEnergy) != 0) {
        kernels::PairTerms t;
        if (law.template evaluate<kernels::kEnergy>(g, t)) acc += t.energy;
      }
    });
  }
  void end_row(std::size_t i) {
    each([&](const auto& law, double& acc) {
      terms.template add_energy<std::decay_t<decltype(law)>>(i, acc);
    });
  }
  double total() const {
    double sum = 0;
    for (const double v : u) sum += v;
    return sum;
  }

 private:
  template <class F>
  void each(F&& f) {
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      (f(std::get<I>(laws), u[I]), ...);
    }(std::index_sequence_for<Laws...>{});
  }
};

// Per-grain force-moment tensor M^i = (1/r_i) Σ_j F^ij ⊗ b^ij (r_i grain radius, b^ij the branch
// vector from i's centre to the contact point), components xx, xy, yx, yy: each law's force on the
// pair at the contact point that law reports, then the per-grain part (terms.add_moment: the
// wall's contact below the grain). Laws in a row of the list that report the same contact point
// (the contact, friction and cohesion all act where the centre line splits as D_i : D_j) have
// their forces summed first and one moment added; a law acting elsewhere adds its own moment.
template <class Terms, class... Laws>
struct MomentPass {
  const Terms& terms;
  std::tuple<Laws...> laws;
  const double* diameter;
  std::array<double, 4>* m;

  void begin_row(std::size_t, int) {}
  void pair(const kernels::PairGeometry& g) {
    Point at{};
    std::apply([&](const auto&... law) { (add(law, g, at), ...); }, laws);
    flush(g, at);
  }
  void end_row(std::size_t i) { terms.add_moment(i, m[i]); }

 private:
  // The summed force of the laws acting at one contact point (arm: kernels/pair.hpp).
  struct Point {
    double fx = 0, fy = 0, arm = 0;
    bool acts = false;
  };
  void flush(const kernels::PairGeometry& g, const Point& at) const {
    if (!at.acts) return;
    const double fx = at.fx, fy = at.fy;
    const double wi = at.arm, wj = 1.0 - wi;
    const double bix = -wi * g.dx, biy = -wi * g.dy;  // branch vector of i
    const double bjx = wj * g.dx, bjy = wj * g.dy;    // branch vector of j (force on j is -F)
    const double inv_ri = 2.0 / diameter[g.si], inv_rj = 2.0 / diameter[g.sj];
    std::array<double, 4>& mi = m[g.i];
    std::array<double, 4>& mj = m[g.j];
    mi[0] += inv_ri * fx * bix;
    mi[1] += inv_ri * fx * biy;
    mi[2] += inv_ri * fy * bix;
    mi[3] += inv_ri * fy * biy;
    mj[0] += inv_rj * (-fx) * bjx;
    mj[1] += inv_rj * (-fx) * bjy;
    mj[2] += inv_rj * (-fy) * bjx;
    mj[3] += inv_rj * (-fy) * bjy;
  }
  template <class L>
  void add(const L& law, const kernels::PairGeometry& g, Point& at) const {
    if constexpr ((L::provides & kernels::kForce) != 0) {
      static_assert((L::provides & kernels::kBranch) != 0,
                    "a pair law with a force says where it acts (kernels/pair.hpp, kBranch)");
      kernels::PairTerms t;
      if (!law.template evaluate<kernels::kForce | kernels::kBranch>(g, t)) return;
      if (at.acts && t.arm != at.arm) {  // another contact point: the moment of the ones before
        flush(g, at);
        at = Point{};
      }
      at.fx += t.fx;
      at.fy += t.fy;
      at.arm = t.arm;
      at.acts = true;
    }
  }
};

// φ's lens sums of every pair (φ on demand, and every φ_i at once where φ is kept only where it
// changes): the laws' areas seen by i and by j into acc.
template <class... Laws>
struct PhiPass {
  std::tuple<Laws...> laws;
  double* acc;
  void begin_row(std::size_t, int) {}
  void pair(const kernels::PairGeometry& g) {
    std::apply([&](const auto&... law) { (add(law, g), ...); }, laws);
  }
  void end_row(std::size_t) {}

 private:
  template <class L>
  void add(const L& law, const kernels::PairGeometry& g) {
    if constexpr ((L::provides & kernels::kPhi) != 0) {
      kernels::PairTerms t;
      if (!law.template evaluate<kernels::kPhi>(g, t)) return;
      acc[g.i] += t.phi_i;
      acc[g.j] += t.phi_j;
    }
  }
};

}  // namespace shields
