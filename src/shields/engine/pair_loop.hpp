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
// which laws a model runs is chosen in engine/simulation_passes.hpp. The list holds the per-grain
// laws too (kernels/grain.hpp: the wall, gravity, the Coulomb wall), which every pass runs on grain
// i at the end of its row (GrainFinish in the force pass), after its pair sums.
#include <array>
#include <cstddef>
#include <cstdint>
#include <tuple>
#include <type_traits>
#include <utility>

#include "shields/engine/periodic.hpp"
#include "shields/kernels/grain.hpp"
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

// The laws of a list that act on pairs, and those that act on each grain alone (kernels/pair.hpp,
// kernels/grain.hpp), in the list's order.
template <bool Grain, class In, class Out = kernels::TypeList<>>
struct LawsOfKind {
  using type = Out;
};
template <bool Grain, class L, class... Rest, class... Out>
struct LawsOfKind<Grain, kernels::TypeList<L, Rest...>, kernels::TypeList<Out...>>
    : LawsOfKind<Grain, kernels::TypeList<Rest...>,
                 std::conditional_t<kernels::GrainLaw<L> == Grain, kernels::TypeList<Out..., L>,
                                    kernels::TypeList<Out...>>> {};
template <class List>
using PairLawsOf = typename LawsOfKind<false, List>::type;
template <class List>
using GrainLawsOf = typename LawsOfKind<true, List>::type;

template <class L>
inline constexpr bool provides_torque = (L::provides & kernels::kTorque) != 0;

// The per-grain contributions of a grain law to a pass's arrays: the force components it has,
// its torque (torques exist where a law provides them: the model refuses a torque without
// rotation, model/model.hpp).
template <class L>
inline void add_grain_force(const kernels::GrainTerms& t, std::size_t i, const GrainArrays& a) {
  if constexpr ((L::provides & kernels::kForceX) != 0) a.fx[i] += t.fx;
  if constexpr ((L::provides & kernels::kForceY) != 0) a.fy[i] += t.fy;
  if constexpr (provides_torque<L>) a.tq[i] += t.torque;
}

// φ_i as the pass's lens sum leaves it (no normalisation: the pass sums no φ).
struct NoPhi {
  static constexpr bool on = false;
  double operator()(double sum, int, double) const { return sum; }
};

// The end of grain i's row in the force pass, once its pair sums are in (and, threaded, the spill
// of earlier blocks): the grain laws in turn (their forces, torques and contacts added to i), then
// φ_i from its lens sum (Phi: the normalisation, docs/model.md §4, or NoPhi). Returns the contacts
// it counted.
template <class Phi, class... Laws>
struct GrainFinish {
  static constexpr bool with_phi = Phi::on;
  static constexpr unsigned need = kernels::kForce | kernels::kAdvance;
  std::tuple<Laws...> laws;
  Phi phi_of;
  const double* y;
  const std::uint8_t* species;
  GrainArrays a;

  int operator()(std::size_t i) const {
    const kernels::GrainGeometry g{i, species[i], y[i]};
    int contacts = 0;
    std::apply([&](const auto&... law) { ((contacts += add(law, g)), ...); }, laws);
    if constexpr (with_phi) a.phi[i] = phi_of(a.phi[i], g.s, g.y);
    return contacts;
  }

 private:
  template <class L>
  int add(const L& law, const kernels::GrainGeometry& g) const {
    static_assert(kernels::GrainLaw<L>, "the grain operator runs grain laws (kernels/grain.hpp)");
    kernels::GrainTerms t;
    if (!law.template evaluate<need>(g, t)) return 0;
    add_grain_force<L>(t, g.i, a);
    return (L::provides & kernels::kContact) != 0 ? 1 : 0;
  }
};

// The force pass: the pair laws in turn on every pair, the row sums added to grain i at the end
// of its row, then (unless i < defer_end, see SpillSink) the grain operator (`finish`: the grain
// laws, the φ normalisation).
template <class Sink, class Finish, class... Laws>
struct ForcePass {
  static constexpr bool with_phi = Finish::with_phi;
  static constexpr bool torques = (provides_torque<Laws> || ...);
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
    static_assert(kernels::PairLaw<L>, "the pair loop runs pair laws (kernels/pair.hpp)");
    kernels::PairTerms t;
    if (!law.template evaluate<need>(g, t)) return;
    if constexpr ((L::provides & kernels::kForce) != 0) {
      sum.fx += t.fx;
      sum.fy += t.fy;
      out.add_force(g.j, -t.fx, -t.fy);
    }
    if constexpr (provides_torque<L>) {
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
    if constexpr (torques) out.a.tq[i] += sum.torque;
    if constexpr (with_phi) out.a.phi[i] += sum.phi;
    if (i >= defer_end) contacts += finish(i);
  }
};

// Calls f(law, index) for each law of a tuple, in order.
template <class Tuple, class F>
inline void for_each_law(Tuple& laws, F&& f) {
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    (f(std::get<I>(laws), std::integral_constant<std::size_t, I>{}), ...);
  }(std::make_index_sequence<std::tuple_size_v<Tuple>>{});
}

// The potential energy: the laws' energies, pair parts on every pair and grain parts at the end of
// each row, in one sum per pair law, law by law in the list's order, then added up in that order.
// A grain law's energy joins the sum of the pair law before it in the list (the wall's and
// gravity's the contact's, the Coulomb wall's the tangential springs'): one sum per kind of
// contact, whose order depends on the rows only.
template <class... Laws>
struct EnergyPass {
  static constexpr std::size_t count = sizeof...(Laws);
  std::tuple<Laws...> laws;
  const double* y;
  const std::uint8_t* species;
  double u[count] = {};

  void begin_row(std::size_t, int) {}
  void pair(const kernels::PairGeometry& g) {
    for_each_law(laws, [&](const auto& law, auto k) {
      using L = std::decay_t<decltype(law)>;
      if constexpr (kernels::PairLaw<L> && (L::provides & kernels::kEnergy) != 0) {
        kernels::PairTerms t;
        if (law.template evaluate<kernels::kEnergy>(g, t)) u[k] += t.energy;
      }
    });
  }
  void end_row(std::size_t i) {
    const kernels::GrainGeometry g{i, species[i], y[i]};
    for_each_law(laws, [&](const auto& law, auto k) {
      using L = std::decay_t<decltype(law)>;
      if constexpr (kernels::GrainLaw<L> && (L::provides & kernels::kEnergy) != 0) {
        kernels::GrainTerms t;
        constexpr std::size_t sum = sum_of(decltype(k)::value);
        if (law.template evaluate<kernels::kEnergy>(g, t)) u[sum] += t.energy;
      }
    });
  }
  double total() const {
    double sum = 0;
    for (const double v : u) sum += v;
    return sum;
  }

 private:
  // The sum law k's energy joins: its own for a pair law (or a grain law first in the list), else
  // that of the nearest pair law before it.
  static constexpr std::size_t sum_of(std::size_t k) {
    constexpr bool pair[count] = {kernels::PairLaw<Laws>...};
    std::size_t s = k;
    while (s > 0 && !pair[s]) --s;
    return pair[s] ? s : k;
  }
};

// Per-grain force-moment tensor M^i = (1/r_i) Σ_j F^ij ⊗ b^ij (r_i grain radius, b^ij the branch
// vector from i's centre to the contact point), components xx, xy, yx, yy: each pair law's force
// on the pair at the contact point that law reports, then each grain law's force at its own
// contact point (the wall's, below the grain; a grain law without kBranch acts at the centre and
// adds none). Pair laws in a row of the list that report the same contact point (the contact,
// friction and cohesion all act where the centre line splits as D_i : D_j) have their forces
// summed first and one moment added; a law acting elsewhere adds its own moment.
template <class... Laws>
struct MomentPass {
  std::tuple<Laws...> laws;
  const double* diameter;
  std::array<double, 4>* m;
  const double* y = nullptr;  // heights and species of the grains (the grain laws)
  const std::uint8_t* species = nullptr;

  void begin_row(std::size_t, int) {}
  void pair(const kernels::PairGeometry& g) {
    Point at{};
    std::apply([&](const auto&... law) { (add(law, g, at), ...); }, laws);
    flush(g, at);
  }
  void end_row(std::size_t i) {
    if constexpr ((kernels::GrainLaw<Laws> || ...)) {
      const kernels::GrainGeometry g{i, species[i], y[i]};
      std::apply([&](const auto&... law) { (add_grain(law, g), ...); }, laws);
    }
  }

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
    if constexpr (kernels::PairLaw<L> && (L::provides & kernels::kForce) != 0) {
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
  // A grain law's force at its contact point r_i + (bx, by): the components it has.
  template <class L>
  void add_grain(const L& law, const kernels::GrainGeometry& g) const {
    if constexpr (kernels::GrainLaw<L> && (L::provides & kernels::kBranch) != 0) {
      kernels::GrainTerms t;
      if (!law.template evaluate<kernels::kForce | kernels::kBranch>(g, t)) return;
      const double inv_r = 2.0 / diameter[g.s];
      std::array<double, 4>& mi = m[g.i];
      if constexpr ((L::provides & kernels::kForceX) != 0) {
        mi[0] += inv_r * t.fx * t.bx;
        mi[1] += inv_r * t.fx * t.by;
      }
      if constexpr ((L::provides & kernels::kForceY) != 0) {
        mi[2] += inv_r * t.fy * t.bx;
        mi[3] += inv_r * t.fy * t.by;
      }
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
