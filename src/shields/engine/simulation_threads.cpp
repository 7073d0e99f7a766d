// The threaded policy of Simulation (docs/performance.md, "OpenMP threads").
#include <algorithm>
#include <cstdlib>

#include "shields/engine/simulation.hpp"
#include "shields/engine/simulation_passes.hpp"

namespace shields {

using engine_detail::team_rank;
using engine_detail::team_size;

// ---------------------------------------------------------------------------------------------
// Threaded policy. The grains (in list order) are cut into threads_ contiguous blocks. A block's
// rows of the half list write to its own grains and to grains of later blocks (j > i); the latter
// go to a private spill buffer, added in block order once every pair loop is done. Blocks, spill
// extents and the order of every sum depend only on n, the list and threads_, never on
// scheduling: the results are bitwise reproducible for a given thread count.

int Simulation::default_threads() {
  // Threads are opt-in: SHIELDS_THREADS, else OMP_NUM_THREADS when it is set explicitly (then
  // omp_get_max_threads(), which follows it), else one. Several runs often share the machine (the
  // sweep driver runs one per core), and libgomp's spinning waits make an oversubscribed threaded
  // run several times slower than a serial one (docs/performance.md).
  static const int t = [] {
    auto positive = [](const char* e) -> long {
      if (!e) return 0;
      char* end = nullptr;
      const long v = std::strtol(e, &end, 10);
      return end != e && (*end == '\0' || *end == ',') && v > 0 ? v : 0;
    };
    if (const long v = positive(std::getenv("SHIELDS_THREADS")))
      return static_cast<int>(std::min<long>(v, max_threads));
#ifdef _OPENMP
    if (positive(std::getenv("OMP_NUM_THREADS")))
      return std::clamp(omp_get_max_threads(), 1, max_threads);
#endif
    return 1;
  }();
  return t;
}

int Simulation::effective_threads(int requested) const {
  int eff = requested > 0 ? requested : default_threads();
#ifndef _OPENMP
  eff = 1;
#endif
  const std::size_t n = state_.size();
  if (n < parallel_min_n || lazy_phi_) return 1;  // φ only where it changes: serial
  // At least ~1000 grains a block: below that the spill and the fork cost more than they save.
  const std::size_t cap = std::min<std::size_t>(max_threads, std::max<std::size_t>(1, n / 1000));
  return static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(std::max(eff, 1)), cap));
}

void Simulation::init_threads() {
  threads_ = effective_threads(requested_threads_);
  partition_builds_ = -1;
}

void Simulation::set_threads(int t) {
  requested_threads_ = t > 0 ? t : 0;
  const int eff = effective_threads(requested_threads_);
  if (eff == threads_) return;
  threads_ = eff;
  partition_builds_ = -1;
  // Forces, φ and observables as a run with this count from the start would have them, so that a
  // restored run that sets its count after construction continues bit for bit.
  compute_forces();
  update_fluid_velocity();
  measure();
}

void Simulation::update_partition() {
  const int T = threads_;
  if (partition_builds_ == list_.builds() && block_.size() == static_cast<std::size_t>(T) + 1)
    return;
  const std::size_t n = state_.size();
  const std::uint32_t* st = list_.start().data();
  const std::uint32_t* nb = list_.neighbors().data();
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
  spill_tq_.resize(frictional_ ? spill_off_[T] : 0);
  partial_.resize(T);
  partition_builds_ = list_.builds();
}

// Rows [i0, i1) of block b that may have received spill: add it in block order, then finalise.
template <class Config>
std::int64_t Simulation::finalize_rows(std::size_t i0, std::size_t i1, std::size_t b) {
  const auto finish = grain_finish<Config>();
  std::int64_t contacts = 0;
  for (std::size_t i = i0; i < i1; ++i) {
    double sx = 0, sy = 0, sphi = 0, stq = 0;
    for (std::size_t t = 0; t < b; ++t) {
      if (i >= reach_[t]) continue;
      const std::size_t k = spill_off_[t] + (i - block_[t + 1]);
      sx += spill_fx_[k];
      sy += spill_fy_[k];
      if constexpr (Config::with_phi) sphi += spill_phi_[k];
      if constexpr (Config::friction) stq += spill_tq_[k];
    }
    fx_[i] += sx;
    fy_[i] += sy;
    if constexpr (Config::friction) torque_[i] += stq;
    if constexpr (Config::with_phi) phi_[i] += sphi;
    contacts += finish(i);
  }
  return contacts;
}

// Forces and φ with threads_ blocks; with then_second_half also u_i, B(dt/2), O(dt/2) and the
// observables of each block (its grains are final once its own deferred rows are done).
// Blocks are dealt to the team round-robin, so a smaller team than asked for gives the same bits.
template <class Config>
void Simulation::threaded_forces(bool then_second_half, double dt) {
  update_partition();
  const int T = threads_;
  const PairSource src = pair_source();
#pragma omp parallel num_threads(T)
  {
    const int rank = team_rank(), size = team_size();
    for (int b = rank; b < T; b += size) {
      const std::size_t lo = block_[b], hi = block_[b + 1];
      std::fill(fx_.begin() + lo, fx_.begin() + hi, 0.0);
      std::fill(fy_.begin() + lo, fy_.begin() + hi, 0.0);
      if constexpr (Config::with_phi) std::fill(phi_.begin() + lo, phi_.begin() + hi, 0.0);
      const std::size_t so = spill_off_[b], se = spill_off_[b + 1];
      std::fill(spill_fx_.begin() + so, spill_fx_.begin() + se, 0.0);
      std::fill(spill_fy_.begin() + so, spill_fy_.begin() + se, 0.0);
      if constexpr (Config::with_phi)
        std::fill(spill_phi_.begin() + so, spill_phi_.begin() + se, 0.0);
      double* tq = nullptr;
      double* spill_tq = nullptr;
      if constexpr (Config::friction) {
        std::fill(torque_.begin() + lo, torque_.begin() + hi, 0.0);
        std::fill(spill_tq_.begin() + so, spill_tq_.begin() + se, 0.0);
        tq = torque_.data();
        spill_tq = spill_tq_.data() + so;
      }
      partial_[b] = Partial{};
      const SpillSink sink{{fx_.data(), fy_.data(), phi_.data(), tq},
                           {spill_fx_.data() + so, spill_fy_.data() + so, spill_phi_.data() + so,
                            spill_tq},
                           hi};
      with_force_pass<Config>(sink, defer_end_[b], [&](auto& pass) {
        for_each_row(src, lo, hi, pass);
        partial_[b].contacts = pass.contacts;
      });
    }
#pragma omp barrier
    for (int b = rank; b < T; b += size) {
      partial_[b].contacts += finalize_rows<Config>(block_[b], defer_end_[b], b);
      if (then_second_half) (this->*second_half_)(block_[b], block_[b + 1], dt, partial_[b]);
    }
  }
  std::int64_t contacts = 0;
  for (int b = 0; b < T; ++b) contacts += partial_[b].contacts;
  if (then_second_half) combine_observables(partial_.data(), T);
  obs_.contacts = contacts;
  if constexpr (Config::with_phi) phi_current_ = true;
}

void Simulation::threaded_forces_dispatch(bool then_second_half, double dt) {
  with_pair_config([&](auto config) {
    threaded_forces<decltype(config)>(then_second_half, dt);
  });
}

bool Simulation::threaded_first_half(double dt) {
  update_partition();
  const int T = threads_;
  const bool have_ref = list_.x_ref().size() == state_.size();
  double d2[max_threads];
#pragma omp parallel num_threads(T)
  {
    const int rank = team_rank(), size = team_size();
    for (int b = rank; b < T; b += size)
      d2[b] = (this->*first_half_)(block_[b], block_[b + 1], dt, have_ref);
  }
  double d2max = 0;
  for (int b = 0; b < T; ++b) d2max = std::max(d2max, d2[b]);
  return !have_ref || d2max > 0.25 * model_.skin * model_.skin;
}

}  // namespace shields
