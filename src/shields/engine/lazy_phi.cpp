#include "shields/engine/lazy_phi.hpp"

#include <algorithm>
#include <cmath>

#include "shields/engine/periodic.hpp"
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

template <bool Table>
double LazyPhi::lens_sum(const State& s, std::size_t i, const kernels::LensPhi<Table>& lens) const {
  const double W = s.width, inv_w = 1.0 / W, xi = s.x[i], yi = s.y[i];
  const int si = s.species[i];
  double sum = 0;
  for (std::uint32_t k = start_[i]; k < start_[i + 1]; ++k) {
    const std::uint32_t j = nb_[k];
    double dx = min_image(xi - s.x[j], W, inv_w);
    if (!image_.empty() && image_[k]) dx = other_image(dx, W);
    const double dy = yi - s.y[j];
    const double r2 = dx * dx + dy * dy;
    const int p = si * 2 + s.species[j];
    if (!(r2 < lens.range2[p])) continue;
    sum += lens.area_i(kernels::PairGeometry{i, j, k, si, s.species[j], p, dx, dy, r2});
  }
  return sum;
}

// φ_i of the empty-wall rule (docs/model.md §4): (own disk + lenses) / π R_i².
double LazyPhi::phi_of(const State& s, std::size_t i, const Geometry& g) const {
  const int si = s.species[i];
  const double sum = g.use_tables ? lens_sum<true>(s, i, g.tables) : lens_sum<false>(s, i, g.exact);
  return (sum + g.own_area[si]) / g.phi_area[si];
}

void LazyPhi::exact(const State& s, double* out, const Geometry& g) const {
  for (std::size_t i = 0; i < s.size(); ++i) out[i] = phi_of(s, i, g);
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

// Every φ_i from the half list, each pair once (the exact model's sum).
void LazyPhi::evaluate_half(const State& s, double* phi, const Geometry& g,
                            const PairSource& half) {
  const std::size_t n = s.size();
  std::fill(phi, phi + n, 0.0);
  if (g.use_tables) {
    PhiPass<kernels::LensPhi<true>> pass{{g.tables}, phi};
    for_each_row(half, 0, n, pass);
  } else {
    PhiPass<kernels::LensPhi<false>> pass{{g.exact}, phi};
    for_each_row(half, 0, n, pass);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const int si = s.species[i];
    phi[i] = (phi[i] + g.own_area[si]) / g.phi_area[si];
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
    evaluate_half(s, phi, g, half);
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
  for (std::size_t i = 0; i < n; ++i) {
    const double b = bound_[i] + row_increment(nb_.data(), start_[i], start_[i + 1], sp,
                                               chord_ + sp[i] * 2, sx, sy, sx[i], sy[i]);
    bound_[i] = b;
    if (b > tolerance_) updated_.push_back(static_cast<std::uint32_t>(i));  // due
  }
  if (3 * updated_.size() > n) {  // most of the bed is due: evaluate it all, and stay so a while
    updated_.clear();
    evaluate_half(s, phi, g, half);
    full_left_ = backoff_ - 1;
    backoff_ = std::min(2 * backoff_, max_backoff);
    return;
  }
  backoff_ = 1;
  for (const std::uint32_t i : updated_) {
    phi[i] = phi_of(s, i, g);
    bound_[i] = 0.0;
  }
  evaluations_ += static_cast<std::int64_t>(updated_.size());
}

void LazyPhi::permute(const std::vector<std::uint32_t>& order) {
  if (bound_.size() != order.size()) return;  // before the first rows: nothing to follow
  scratch_.resize(bound_.size());
  for (std::size_t k = 0; k < order.size(); ++k) scratch_[k] = bound_[order[k]];
  bound_.swap(scratch_);
}

}  // namespace shields
