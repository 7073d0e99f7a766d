#include "shields/engine/lazy_phi.hpp"

#include <algorithm>
#include <cmath>

#include "shields/kernels/lens.hpp"

namespace shields {

void LazyPhi::configure(double tolerance, const Geometry& g) {
  tolerance_ = tolerance;
  for (int si = 0; si < 2; ++si)
    for (int sj = 0; sj < 2; ++sj)
      chord_[si * 2 + sj] =
          2.0 * std::min(g.exact.radius[si], g.exact.half_d[sj]) / g.phi_area[si];
}

void LazyPhi::set_rows(const NeighborList& half, std::size_t n) {
  const std::uint32_t* hs = half.start().data();
  const std::uint32_t* hn = half.neighbors().data();
  const bool images = !half.images().empty();
  start_.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t k = hs[i]; k < hs[i + 1]; ++k) {
      ++start_[i + 1];
      ++start_[hn[k] + 1];
    }
  for (std::size_t i = 0; i < n; ++i) start_[i + 1] += start_[i];
  nb_.resize(start_[n]);
  image_.resize(images ? start_[n] : 0);
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  // Row i: the partners j < i (from their rows, ascending), then its own half row (j > i).
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t k = hs[i]; k < hs[i + 1]; ++k) {
      const std::uint32_t j = hn[k];
      const std::uint32_t a = fill[i]++, b = fill[j]++;
      nb_[a] = j;
      nb_[b] = static_cast<std::uint32_t>(i);
      if (images) image_[a] = image_[b] = half.images()[k];
    }
  if (bound_.size() != n) bound_.assign(n, 0.0);
}

namespace {

// φ_i of single grains over their full rows, through the one pair loop (engine/pair_loop.hpp): the
// lenses grain i's circle sees (kOneSide), then the empty-wall rule's normalisation (docs/model.md
// §4): (own disk + lenses) / π R_i².
template <bool Table>
struct RowPhiPass {
  const kernels::LensPhi<Table>& lens;
  const LazyPhi::Geometry& g;
  double* phi;
  double sum = 0;
  int si = 0;
  void begin_row(std::size_t, int s) {
    sum = 0;
    si = s;
  }
  void pair(const kernels::PairGeometry& p) {
    kernels::PairTerms t;
    if (lens.template evaluate<kernels::kPhi | kernels::kOneSide>(p, t)) sum += t.phi_i;
  }
  void end_row(std::size_t i) { phi[i] = (sum + g.own_area[si]) / g.phi_area[si]; }
};

}  // namespace

PairSource LazyPhi::rows(const State& s) const {
  return PairSource{s.x.data(),  s.y.data(),  s.species.data(), start_.data(),
                    nb_.data(),  s.width,     1.0 / s.width,
                    image_.empty() ? nullptr : image_.data()};
}

template <bool Table>
void LazyPhi::phi_of_rows(const State& s, const std::uint32_t* grains, std::size_t count,
                          double* phi, const kernels::LensPhi<Table>& lens,
                          const Geometry& g) const {
  const PairSource src = rows(s);
  const auto n = static_cast<std::ptrdiff_t>(count);
#pragma omp parallel num_threads(threads_) if (threads_ > 1 && count > 256)
  {
    RowPhiPass<Table> pass{lens, g, phi};
#pragma omp for schedule(static)
    for (std::ptrdiff_t k = 0; k < n; ++k) {
      const std::size_t i = grains ? grains[k] : static_cast<std::size_t>(k);
      for_each_row(src, i, i + 1, pass);
    }
  }
}

void LazyPhi::phi_of(const State& s, const std::uint32_t* grains, std::size_t count, double* phi,
                     const Geometry& g) const {
  if (g.use_tables) phi_of_rows<true>(s, grains, count, phi, g.tables, g);
  else phi_of_rows<false>(s, grains, count, phi, g.exact, g);
}

void LazyPhi::exact(const State& s, double* out, const Geometry& g) const {
  phi_of(s, nullptr, s.size(), out, g);
}

void LazyPhi::evaluate_all(const State& s, double* phi, const Geometry& g) {
  exact(s, phi, g);
  bound_.assign(s.size(), 0.0);
  evaluations_ += static_cast<std::int64_t>(s.size());
}

namespace {

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(SHIELDS_NO_CLONES)
#define SHIELDS_LAZY_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define SHIELDS_LAZY_CLONES
#endif

// Row i's bound increment Σ_j c[s_j] (|Δx_i − Δx_j| + |Δy_i − Δy_j|) over entries [k0, k1).
SHIELDS_LAZY_CLONES double row_increment(const std::uint32_t* nb, std::uint32_t k0,
                                         std::uint32_t k1, const std::uint8_t* sp,
                                         const double* c, const double* sx, const double* sy,
                                         double xi, double yi) {
  double b = 0;
  for (std::uint32_t k = k0; k < k1; ++k) {
    const std::uint32_t j = nb[k];
    b += c[sp[j]] * (std::abs(xi - sx[j]) + std::abs(yi - sy[j]));
  }
  return b;
}

}  // namespace

void LazyPhi::set_mode(std::int64_t full_left, std::int64_t backoff) {
  full_left_ = full_left;
  backoff_ = backoff;
}

namespace {

// The lens sums of rows [lo, hi) of the half list into acc (each pair once, to both grains).
void half_lens_sums(const PairSource& half, std::size_t lo, std::size_t hi, double* acc,
                    const LazyPhi::Geometry& g) {
  if (g.use_tables) {
    PhiPass<kernels::LensPhi<true>> pass{{g.tables}, acc};
    for_each_row(half, lo, hi, pass);
  } else {
    PhiPass<kernels::LensPhi<false>> pass{{g.exact}, acc};
    for_each_row(half, lo, hi, pass);
  }
}

}  // namespace

// Every φ_i from the half list. One thread: one pass, each pair once (the exact model's sum).
// T threads: the rows in T contiguous blocks, each adding its pairs' lenses into its own copy of
// the sums, the copies then added in block order (the bits depend on T only).
void LazyPhi::evaluate_every(const State& s, double* phi, const Geometry& g,
                             const PairSource& half) {
  const std::size_t n = s.size();
  const int T = threads_;
  const auto un = static_cast<std::size_t>(T);
  if (T > 1) block_sums_.assign(n * un, 0.0);
  else std::fill(phi, phi + n, 0.0);
  const auto count = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel num_threads(T) if (T > 1)
  {
#pragma omp for schedule(static, 1)
    for (int b = 0; b < T; ++b)
      half_lens_sums(half, n * b / un, n * (b + 1) / un,
                     T > 1 ? block_sums_.data() + n * static_cast<std::size_t>(b) : phi, g);
#pragma omp for schedule(static)
    for (std::ptrdiff_t k = 0; k < count; ++k) {
      const auto i = static_cast<std::size_t>(k);
      double sum = phi[i];
      if (T > 1) {
        sum = 0;
        for (std::size_t b = 0; b < un; ++b) sum += block_sums_[n * b + i];
      }
      const int si = s.species[i];
      phi[i] = (sum + g.own_area[si]) / g.phi_area[si];
    }
  }
  std::fill(bound_.begin(), bound_.end(), 0.0);
  all_updated_ = true;
  evaluations_ += static_cast<std::int64_t>(n);
}

void LazyPhi::advance(const State& s, double dt, double* phi, const Geometry& g,
                      const PairSource& half) {
  const std::size_t n = s.size();
  updated_.clear();
  all_updated_ = false;
  if (full_left_ > 0) {  // the every-grain mode: φ exact, no bound needed
    --full_left_;
    evaluate_every(s, phi, g, half);
    return;
  }
  // The step's displacements: the drift moves r_i − r_j by (v_i − v_j) dt, so the pair distance
  // by at most |v_i − v_j| dt <= (|Δv_x| + |Δv_y|) dt.
  step_x_.resize(n);
  step_y_.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    step_x_[k] = dt * s.vx[k];
    step_y_[k] = dt * s.vy[k];
  }
  const std::uint8_t* sp = s.species.data();
  const double* sx = step_x_.data();
  const double* sy = step_y_.data();
  due_.resize(n);
  const auto count = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for num_threads(threads_) schedule(static) if (threads_ > 1)
  for (std::ptrdiff_t k = 0; k < count; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const double b = bound_[i] + row_increment(nb_.data(), start_[i], start_[i + 1], sp,
                                               chord_ + sp[i] * 2, sx, sy, sx[i], sy[i]);
    bound_[i] = b;
    due_[i] = b > tolerance_;
  }
  for (std::size_t i = 0; i < n; ++i)
    if (due_[i]) updated_.push_back(static_cast<std::uint32_t>(i));
  if (3 * updated_.size() > n) {  // most of the bed is due: evaluate it all, and stay so a while
    updated_.clear();
    evaluate_every(s, phi, g, half);
    full_left_ = backoff_ - 1;
    backoff_ = std::min(2 * backoff_, max_backoff);
    return;
  }
  backoff_ = 1;
  phi_of(s, updated_.data(), updated_.size(), phi, g);
  for (const std::uint32_t i : updated_) bound_[i] = 0.0;
  evaluations_ += static_cast<std::int64_t>(updated_.size());
}

void LazyPhi::permute(const std::vector<std::uint32_t>& order) {
  if (bound_.size() != order.size()) return;  // before the first rows: nothing to follow
  scratch_.resize(bound_.size());
  for (std::size_t k = 0; k < order.size(); ++k) scratch_[k] = bound_[order[k]];
  bound_.swap(scratch_);
}

}  // namespace shields
