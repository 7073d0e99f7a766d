// The passes the host back ends run over the step's data (engine/step_data.hpp, free functions
// over StepData; docs/model.md, "Where a back end plugs in"): the serial force pass, the custom
// force, the lazy φ's advance, the sort by cell and the list builds, φ on demand, the energies
// and the grain moments.
#include <algorithm>
#include <cmath>
#include <variant>

#include "shields/engine/simulation_passes.hpp"
#include "shields/engine/step_data.hpp"

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(SHIELDS_NO_CLONES)
#define SHIELDS_CLONES_AVX2 __attribute__((target_clones("avx2", "default")))
#else
#define SHIELDS_CLONES_AVX2
#endif

namespace shields {

using engine_detail::images_of;

namespace {

template <class T>
void permute(std::vector<T>& v, const std::vector<std::uint32_t>& order, std::vector<T>& scratch,
             int threads) {
  scratch.resize(v.size());
  const auto n = static_cast<std::ptrdiff_t>(order.size());
  if (threads > 1) {
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::ptrdiff_t k = 0; k < n; ++k) scratch[k] = v[order[k]];
  } else {
    for (std::ptrdiff_t k = 0; k < n; ++k) scratch[k] = v[order[k]];
  }
  v.swap(scratch);
}

template <class Config>
void serial_forces(StepData& d, const PairSource& src) {
  BedState& bed = d.bed_;
  std::fill(bed.fx.begin(), bed.fx.end(), 0.0);
  std::fill(bed.fy.begin(), bed.fy.end(), 0.0);
  if constexpr (Config::with_phi) std::fill(bed.phi.begin(), bed.phi.end(), 0.0);
  if constexpr (Config::rotation) std::fill(bed.torque.begin(), bed.torque.end(), 0.0);
  double* tq = Config::rotation ? bed.torque.data() : nullptr;
  d.with_force_pass<Config>(DirectSink{{bed.fx.data(), bed.fy.data(), bed.phi.data(), tq}}, 0,
                            [&](auto& pass) {
                              for_each_row(src, 0, bed.state.size(), pass);
                              d.obs_.contacts = pass.contacts;
                            });
  if constexpr (Config::with_phi) d.phi_current_ = true;
}

}  // namespace

// Beside the force pass, which inlines it (a call would leave the rows' source on the stack).
PairSource StepData::pair_source(const NeighborList& list) const {
  return PairSource{bed_.state.x.data(),       bed_.state.y.data(),
                    bed_.state.species.data(), list.start().data(),
                    list.neighbors().data(),   bed_.state.width,
                    1.0 / bed_.state.width,    images_of(list)};
}

// The default full model (φ every step, lens tables, empty wall), serial: compiled for the x86-64
// baseline and, on x86-64 with GCC, for AVX2 as well, picked at load time by the CPU (flatten
// inlines the whole pair loop into each version). Without FMA contraction (CMakeLists.txt:
// -ffp-contract=off) both give the same bits. The frictional full model (with the Coulomb wall or
// the pinning one), and the contacts alone (no φ in the pass: b = 0, or φ only where it changes),
// are cloned the same way. External linkage: the clones' resolvers need it.
namespace engine_detail {
SHIELDS_CLONES_AVX2 __attribute__((flatten)) void forces_full_tabulated(StepData& d) {
  serial_forces<StepData::FullTabulated>(d, d.pair_source());
}
SHIELDS_CLONES_AVX2 __attribute__((flatten)) void forces_friction_tabulated(StepData& d) {
  serial_forces<StepData::FrictionTabulated>(d, d.pair_source());
}
SHIELDS_CLONES_AVX2 __attribute__((flatten)) void forces_coulomb_tabulated(StepData& d) {
  serial_forces<StepData::CoulombTabulated>(d, d.pair_source());
}
SHIELDS_CLONES_AVX2 __attribute__((flatten)) void forces_contacts(StepData& d) {
  serial_forces<StepData::ContactsOnly>(d, d.pair_source());
}
}  // namespace engine_detail

void serial_force_pass(StepData& d) {
  d.with_law_config([&d](auto config) {
    using C = decltype(config);
    using namespace engine_detail;
    if constexpr (std::is_same_v<C, StepData::FullTabulated>) forces_full_tabulated(d);
    else if constexpr (std::is_same_v<C, StepData::FrictionTabulated>) forces_friction_tabulated(d);
    else if constexpr (std::is_same_v<C, StepData::CoulombTabulated>) forces_coulomb_tabulated(d);
    else if constexpr (std::is_same_v<C, StepData::ContactsOnly>) forces_contacts(d);
    else serial_forces<C>(d, d.pair_source());
  });
}

void force_pass_over(StepData& d, const PairSource& src) {
  d.with_law_config([&](auto config) { serial_forces<decltype(config)>(d, src); });
}

// The force pass's force of rows [i0, i1) kept, the custom force added (docs/python.md).
void add_custom_force(StepData& d, std::size_t i0, std::size_t i1) {
  BedState& bed = d.bed_;
  for (std::size_t i = i0; i < i1; ++i) {
    d.pass_fx_[i] = bed.fx[i];
    d.pass_fy_[i] = bed.fy[i];
    bed.fx[i] = d.pass_fx_[i] + d.custom_fx_[i];
    bed.fy[i] = d.pass_fy_[i] + d.custom_fy_[i];
  }
}

void advance_lazy_phi(StepData& d, double dt) {
  BedState& bed = d.bed_;
  d.lazy_.advance(bed.state, dt, bed.phi.data(), d.ff_.lazy_geometry(),
                  d.pair_source(d.phi_list_));
  if (d.lazy_.all_updated()) {
    d.update_fluid_velocity();
    return;
  }
  const double v0 = d.drive_.v0;
  std::visit(
      [&](const auto& f) {
        if constexpr (!kernels::is_coupled_fluid<std::decay_t<decltype(f)>>)
          for (const std::uint32_t i : d.lazy_.updated()) bed.fluid_u[i] = v0 * f(bed.phi[i]);
      },
      d.model_.fluid_profile);
}

void sort_by_cell(StepData& d, int threads) {
  State& s = d.bed_.state;
  StepData::SortScratch& k = d.sort_;
  NeighborList::cell_order(s.x, s.y, s.width, d.ff_.range.cell_size, k.order, k.keys);
  permute(s.x, k.order, k.d, threads);
  permute(s.y, k.order, k.d, threads);
  permute(s.vx, k.order, k.d, threads);
  permute(s.vy, k.order, k.d, threads);
  permute(s.species, k.order, k.u8, threads);
  permute(s.id, k.order, k.i64, threads);
  if (d.ff_.frictional) permute(s.omega, k.order, k.d, threads);
  if (d.has_custom_force()) {  // the custom force follows its grains
    permute(d.custom_fx_, k.order, k.d, threads);
    permute(d.custom_fy_, k.order, k.d, threads);
  }
  if (d.ff_.lazy_phi) {  // the cache follows its grains
    permute(d.bed_.phi, k.order, k.d, threads);
    permute(d.bed_.fluid_u, k.order, k.d, threads);
    d.lazy_.permute(k.order);
  }
  if (d.model_.turbulence.on) {  // the eddies follow their grains
    d.eddies_.permute(k.order);
    permute(d.bed_.fluct_x, k.order, k.d, threads);
    permute(d.bed_.fluct_y, k.order, k.d, threads);
  }
}

void build_lists(StepData& d, const std::vector<double>& x, const std::vector<double>& y,
                 int threads) {
  const State& s = d.bed_.state;
  if (!d.ff_.lazy_phi) {
    d.list_.build(x, y, s.species, s.width, d.ff_.range, threads);
    return;
  }
  d.phi_list_.build(x, y, s.species, s.width, d.ff_.phi_range, threads);
  d.list_.build_subset(d.phi_list_, x, y, s.species, s.width, d.ff_.range);
  d.lazy_.set_rows(d.phi_list_, s.size());
}

namespace {

// φ on demand when the fluid law does not need it every step: a separate list with the φ range.
template <bool Table>
void compute_phi_on_demand(StepData& d) {
  const ForceField& ff = d.ff_;
  const State& s = d.bed_.state;
  PairRange r = ff.range;
  double largest = 0;
  for (int p = 0; p < 4; ++p) {
    const double cut = std::sqrt(ff.pair_phi2[p]);
    r.cutoff2[p] = cut * cut * (1.0 + 1e-12);
    largest = std::max(largest, cut);
  }
  r.cell_size = largest;
  // Grains must be in cell order for the list; work on sorted copies, then scatter back.
  std::vector<std::uint32_t> order;
  std::vector<std::int64_t> keys;
  NeighborList::cell_order(s.x, s.y, s.width, r.cell_size, order, keys);
  const std::size_t n = s.size();
  std::vector<double> xs(n), ys(n);
  std::vector<std::uint8_t> ss(n);
  for (std::size_t k = 0; k < n; ++k) {
    xs[k] = s.x[order[k]];
    ys[k] = s.y[order[k]];
    ss[k] = s.species[order[k]];
  }
  NeighborList phi_list;
  phi_list.build(xs, ys, ss, s.width, r);
  std::vector<double> acc(n, 0.0);
  const PairSource src{xs.data(), ys.data(), ss.data(), phi_list.start().data(),
                       phi_list.neighbors().data(), s.width, 1.0 / s.width,
                       images_of(phi_list)};
  PhiPass<kernels::LensPhi<Table>> pass{{ff.lens_phi<Table>()}, acc.data()};
  for_each_row(src, 0, n, pass);
  for (std::size_t k = 0; k < n; ++k)
    d.bed_.phi[order[k]] = ff.normalised_phi(d.model_.phi_wall, acc[k], ss[k], ys[k]);
  d.phi_current_ = true;
}

}  // namespace

const std::vector<double>& phi_on_demand(StepData& d) {
  if (d.ff_.lazy_phi) {
    if (!d.phi_current_) {
      d.phi_exact_.resize(d.bed_.state.size());
      d.lazy_.exact(d.bed_.state, d.phi_exact_.data(), d.ff_.lazy_geometry());
      d.phi_current_ = true;
    }
    return d.phi_exact_;
  }
  if (!d.phi_current_) {
    if (d.ff_.use_lens_table) compute_phi_on_demand<true>(d);
    else compute_phi_on_demand<false>(d);
  }
  return d.bed_.phi;
}

// Every law's pair energies and grain parts (EnergyPass), added law by law.
double energy_over(const StepData& d, const PairSource& src) {
  double u = 0;
  d.with_law_config(
      [&](auto config) {
        auto pass = d.energy_pass<decltype(config)>();
        for_each_row(src, 0, d.bed_.state.size(), pass);
        u = pass.total();
      },
      false);
  return u;
}

std::vector<GrainMoment> moments_over(const StepData& d, const PairSource& src) {
  std::vector<GrainMoment> m(d.bed_.state.size(), GrainMoment{0, 0, 0, 0});
  d.with_law_config(
      [&](auto config) {
        auto pass = d.moment_pass<decltype(config)>(m.data());
        for_each_row(src, 0, d.bed_.state.size(), pass);
      },
      false);
  return m;
}

}  // namespace shields
