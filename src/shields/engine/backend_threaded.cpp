// The threaded back end (engine/backend.hpp; docs/performance.md, "OpenMP threads"). The grains
// (in list order) are cut into threads_ contiguous blocks. A block's rows of the half list write
// to its own grains and to grains of later blocks (j > i); the latter go to a private spill
// buffer, added in block order once every pair loop is done. Blocks, spill extents and the order
// of every sum depend only on n, the list and threads_, never on scheduling: the results are
// bitwise reproducible for a given thread count.
#include <algorithm>

#include "shields/engine/backend.hpp"
#include "shields/engine/simulation.hpp"
#include "shields/engine/simulation_passes.hpp"

namespace shields {

using engine_detail::team_rank;
using engine_detail::team_size;

void ThreadedBackend::update_partition(const StepData& sim) {
  const int T = threads_;
  const NeighborList& list = sim.list_;
  if (partition_builds_ == list.builds() && block_.size() == static_cast<std::size_t>(T) + 1)
    return;
  const std::size_t n = sim.bed_.state.size();
  const std::uint32_t* st = list.start().data();
  const std::uint32_t* nb = list.neighbors().data();
  // Blocks of equal work rather than equal grain counts: the bed is sorted bottom to top, and the
  // loose top rows have fewer neighbours than the dense bottom. A grain costs its list row plus
  // about `grain_weight` pairs' worth of per-grain work (the two per-grain passes, f(φ)).
  constexpr std::size_t grain_weight = 6;
  const std::size_t total = st[n] + grain_weight * n;
  block_.resize(T + 1);
  block_[0] = 0;
  block_[T] = n;
  for (int b = 1; b < T; ++b) {
    const std::size_t target = total * static_cast<std::size_t>(b) / static_cast<std::size_t>(T);
    std::size_t lo = block_[b - 1], hi = n;  // first i with st[i] + w i >= target
    while (lo < hi) {
      const std::size_t mid = lo + (hi - lo) / 2;
      if (st[mid] + grain_weight * mid < target) lo = mid + 1;
      else hi = mid;
    }
    block_[b] = lo;
  }
  reach_.assign(T, 0);
  defer_end_.assign(T, 0);
  spill_off_.assign(T + 1, 0);
  std::size_t earlier_reach = 0;
  for (int b = 0; b < T; ++b) {
    std::size_t r = block_[b + 1];
    for (std::size_t i = block_[b]; i < block_[b + 1]; ++i)
      if (st[i + 1] > st[i]) r = std::max<std::size_t>(r, nb[st[i + 1] - 1] + 1u);  // rows ascend
    reach_[b] = r;
    spill_off_[b + 1] = spill_off_[b] + (r - block_[b + 1]);
    defer_end_[b] = std::clamp(earlier_reach, block_[b], block_[b + 1]);
    earlier_reach = std::max(earlier_reach, r);
  }
  spill_fx_.resize(spill_off_[T]);
  spill_fy_.resize(spill_off_[T]);
  spill_phi_.resize(spill_off_[T]);
  spill_tq_.resize(sim.ff_.frictional ? spill_off_[T] : 0);
  partial_.resize(T);
  partition_builds_ = list.builds();
}

// Rows [i0, i1) of block b that may have received spill: add it in block order, then finalise.
template <class Config>
std::int64_t ThreadedBackend::finalize_rows(StepData& sim, std::size_t i0, std::size_t i1,
                                            std::size_t b) {
  const auto finish = sim.grain_finish<Config>();
  std::int64_t contacts = 0;
  for (std::size_t i = i0; i < i1; ++i) {
    double sx = 0, sy = 0, sphi = 0, stq = 0;
    for (std::size_t t = 0; t < b; ++t) {
      if (i >= reach_[t]) continue;
      const std::size_t k = spill_off_[t] + (i - block_[t + 1]);
      sx += spill_fx_[k];
      sy += spill_fy_[k];
      if constexpr (Config::with_phi) sphi += spill_phi_[k];
      if constexpr (Config::rotation) stq += spill_tq_[k];
    }
    sim.bed_.fx[i] += sx;
    sim.bed_.fy[i] += sy;
    if constexpr (Config::rotation) sim.bed_.torque[i] += stq;
    if constexpr (Config::with_phi) sim.bed_.phi[i] += sphi;
    contacts += finish(i);
  }
  return contacts;
}

// Forces and φ with threads_ blocks; with then_second_half also u_i, B(dt/2), O(dt/2) and the
// observables of each block (its grains are final once its own deferred rows are done).
// Blocks are dealt to the team round-robin, so a smaller team than asked for gives the same bits.
template <class Config>
void ThreadedBackend::threaded_forces(StepData& sim, bool then_second_half, double dt) {
  update_partition(sim);
  const int T = threads_;
  const PairSource src = sim.pair_source();
  std::vector<double>& fx = sim.bed_.fx;
  std::vector<double>& fy = sim.bed_.fy;
  std::vector<double>& phi = sim.bed_.phi;
  std::vector<double>& torque = sim.bed_.torque;
#pragma omp parallel num_threads(T)
  {
    const int rank = team_rank(), size = team_size();
    for (int b = rank; b < T; b += size) {
      const std::size_t lo = block_[b], hi = block_[b + 1];
      std::fill(fx.begin() + lo, fx.begin() + hi, 0.0);
      std::fill(fy.begin() + lo, fy.begin() + hi, 0.0);
      if constexpr (Config::with_phi) std::fill(phi.begin() + lo, phi.begin() + hi, 0.0);
      const std::size_t so = spill_off_[b], se = spill_off_[b + 1];
      std::fill(spill_fx_.begin() + so, spill_fx_.begin() + se, 0.0);
      std::fill(spill_fy_.begin() + so, spill_fy_.begin() + se, 0.0);
      if constexpr (Config::with_phi)
        std::fill(spill_phi_.begin() + so, spill_phi_.begin() + se, 0.0);
      double* tq = nullptr;
      double* spill_tq = nullptr;
      if constexpr (Config::rotation) {
        std::fill(torque.begin() + lo, torque.begin() + hi, 0.0);
        std::fill(spill_tq_.begin() + so, spill_tq_.begin() + se, 0.0);
        tq = torque.data();
        spill_tq = spill_tq_.data() + so;
      }
      partial_[b] = BlockSums{};
      const SpillSink sink{{fx.data(), fy.data(), phi.data(), tq},
                           {spill_fx_.data() + so, spill_fy_.data() + so, spill_phi_.data() + so,
                            spill_tq},
                           hi};
      sim.with_force_pass<Config>(sink, defer_end_[b], [&](auto& pass) {
        for_each_row(src, lo, hi, pass);
        partial_[b].contacts = pass.contacts;
      });
    }
#pragma omp barrier
    for (int b = rank; b < T; b += size) {
      partial_[b].contacts += finalize_rows<Config>(sim, block_[b], defer_end_[b], b);
      if (then_second_half && sim.has_custom_force()) add_custom_force(sim, block_[b], block_[b + 1]);
      if (then_second_half) sim.second_half_(sim, block_[b], block_[b + 1], dt, partial_[b]);
    }
  }
  std::int64_t contacts = 0;
  for (int b = 0; b < T; ++b) contacts += partial_[b].contacts;
  if (then_second_half) combine_observables(sim, partial_.data(), T);
  sim.obs_.contacts = contacts;
  if constexpr (Config::with_phi) sim.phi_current_ = true;
}

void ThreadedBackend::dispatch(StepData& sim, bool then_second_half, double dt) {
  sim.with_law_config([&](auto config) {
    threaded_forces<decltype(config)>(sim, then_second_half, dt);
  });
}

void ThreadedBackend::forces(StepData& sim) { dispatch(sim, false, 0.0); }

void ThreadedBackend::forces_and_second_half(StepData& sim, double dt) {
  sim.phi_current_ = false;
  if (!sim.ff_.lazy_phi) {
    dispatch(sim, true, dt);
    return;
  }
  // φ only where it changes (engine/lazy_phi.hpp): the contacts, then the φ_i due (u_i from them),
  // then the second half of each block, in the serial back end's order.
  dispatch(sim, false, dt);
  const std::int64_t contacts = sim.obs_.contacts;
  const int T = threads_;
  if (sim.has_custom_force())
    for (int b = 0; b < T; ++b) add_custom_force(sim, block_[b], block_[b + 1]);
  advance_phi(sim, dt);
#pragma omp parallel num_threads(T)
  {
    const int rank = team_rank(), size = team_size();
    for (int b = rank; b < T; b += size) {
      partial_[b] = BlockSums{};
      sim.second_half_(sim, block_[b], block_[b + 1], dt, partial_[b]);
    }
  }
  combine_observables(sim, partial_.data(), T);
  sim.obs_.contacts = contacts;
}

bool ThreadedBackend::first_half(StepData& sim, double dt) {
  update_partition(sim);
  const int T = threads_;
  const bool have_ref = sim.list_.x_ref().size() == sim.bed_.state.size();
  double d2[Simulation::max_threads];
#pragma omp parallel num_threads(T)
  {
    const int rank = team_rank(), size = team_size();
    for (int b = rank; b < T; b += size)
      d2[b] = sim.first_half_(sim, block_[b], block_[b + 1], dt, have_ref);
  }
  double d2max = 0;
  for (int b = 0; b < T; ++b) d2max = std::max(d2max, d2[b]);
  return !have_ref || list_outdated(sim, d2max);
}

// The observables block by block, added in order as in a step, so that a restored run reports
// the same bits.
void ThreadedBackend::measure(StepData& sim) {
  update_partition(sim);
  const std::int64_t contacts = sim.obs_.contacts;
  for (int b = 0; b < threads_; ++b) {
    partial_[b] = BlockSums{};
    sim.measure_rows_(sim, block_[b], block_[b + 1], partial_[b]);
  }
  combine_observables(sim, partial_.data(), threads_);
  sim.obs_.contacts = contacts;
}

}  // namespace shields
