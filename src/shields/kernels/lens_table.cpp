#include "shields/kernels/lens_table.hpp"

#include <deque>
#include <mutex>
#include <numbers>
#include <tuple>

namespace shields::kernels {

namespace {

long double x_minus_sin_long(long double x) {
  if (x < 0.5L) {
    // x^3/3! - x^5/5! + ... to x^21/21!: truncation below 1e-24 relative for x < 0.5.
    const long double x2 = x * x;
    long double term = x * x2 / 6.0L, sum = 0.0L;
    for (int k = 3; k <= 21; k += 2) {
      sum += term;
      term *= -x2 / static_cast<long double>((k + 1) * (k + 2));
    }
    return sum;
  }
  return x - std::sin(x);
}

}  // namespace

long double lens_area_long(long double R, long double r, long double d) {
  if (d >= R + r) return 0.0L;
  const long double small = std::min(R, r);
  const long double pi = std::numbers::pi_v<long double>;
  if (d <= std::fabs(R - r)) return pi * small * small;
  const long double d2 = d * d, R2 = R * R, r2 = r * r;
  const long double k = (R + r - d) * (d + R - r) * (d - R + r) * (d + R + r);
  const long double h = std::sqrt(std::max(k, 0.0L));
  const long double alpha = std::atan2(h, d2 + R2 - r2);
  const long double beta = std::atan2(h, d2 + r2 - R2);
  return 0.5L * (R2 * x_minus_sin_long(2.0L * alpha) + r2 * x_minus_sin_long(2.0L * beta));
}

LensTable::LensTable(double R, double r, double abs_tol) : R_(R), r_(r) {
  const double lo = std::abs(R - r), hi = R + r;
  lo2_ = lo * lo;
  hi2_ = hi * hi;
  const double small = std::min(R, r);
  full_ = std::numbers::pi * small * small;
  // Double the pieces until the target is met, or until doubling stops paying (the rounding
  // floor of the arithmetic, e.g. where long double is no wider than double).
  double previous = 0;
  for (int pieces = 16;; pieces *= 2) {
    fit(pieces);
    max_error_ = check();
    if (max_error_ <= abs_tol * full_ || pieces >= 4096) break;
    if (pieces >= 64 && max_error_ > 0.5 * previous) {
      fit(pieces / 2);  // the previous fit was as good: keep the smaller table
      max_error_ = check();
      break;
    }
    previous = max_error_;
  }
}

const LensTable& LensTable::cached(double R, double r, double abs_tol) {
  static std::mutex mutex;
  static std::deque<std::pair<std::tuple<double, double, double>, LensTable>> cache;  // stable refs
  const std::lock_guard<std::mutex> lock(mutex);
  const auto key = std::make_tuple(R, r, abs_tol);
  for (const auto& [k, table] : cache)
    if (k == key) return table;
  cache.emplace_back(key, LensTable(R, r, abs_tol));
  return cache.back().second;
}

void LensTable::fit(int pieces) {
  pieces_ = pieces;
  half_ = pieces / 2;
  const long double lo2 = lo2_, hi2 = hi2_;
  const long double width = (hi2 - lo2) / pieces;
  inv_width_ = static_cast<double>(1.0L / width);
  const long double pi = std::numbers::pi_v<long double>;
  coef_.assign(static_cast<std::size_t>(pieces) * ncoef, 0.0);
  constexpr int N = ncoef;
  // Monomial coefficients of the Chebyshev polynomials T_0 .. T_degree.
  long double cheb[N][N] = {};
  cheb[0][0] = 1;
  cheb[1][1] = 1;
  for (int k = 2; k < N; ++k)
    for (int m = 0; m < N; ++m)
      cheb[k][m] = (m > 0 ? 2 * cheb[k - 1][m - 1] : 0.0L) - cheb[k - 2][m];
  for (int p = 0; p < pieces; ++p) {
    const bool inner = p < half_;
    long double f[N];
    for (int m = 0; m < N; ++m) {
      const long double t = std::cos(pi * (m + 0.5L) / N);
      const long double r2 = lo2 + width * (p + 0.5L * (t + 1));
      const long double a = lens_area_long(R_, r_, std::sqrt(r2));
      const long double base = inner ? static_cast<long double>(full_) : 0.0L;
      f[m] = (a - base) / std::sqrt(inner ? r2 - lo2 : hi2 - r2);
    }
    long double mono[N] = {};
    for (int k = 0; k < N; ++k) {
      long double ak = 0;
      for (int m = 0; m < N; ++m) ak += f[m] * std::cos(pi * k * (m + 0.5L) / N);
      ak *= (k == 0 ? 1.0L : 2.0L) / N;
      for (int m = 0; m < N; ++m) mono[m] += ak * cheb[k][m];
    }
    for (int m = 0; m < N; ++m)
      coef_[static_cast<std::size_t>(p) * ncoef + m] = static_cast<double>(mono[m]);
  }
}

double LensTable::check() const {
  double worst = 0;
  const int per_piece = 40;
  const long double lo2 = lo2_, hi2 = hi2_;
  const int total = pieces_ * per_piece;
  auto test = [&](double r2) {
    const long double exact = lens_area_long(R_, r_, std::sqrt(static_cast<long double>(r2)));
    worst = std::max(worst, static_cast<double>(std::fabs((*this)(r2) - exact)));
  };
  for (int k = 0; k <= total; ++k)
    test(static_cast<double>(lo2 + (hi2 - lo2) * k / total));
  for (double e = 1e-3; e > 1e-15; e *= 0.1) {
    test(lo2_ + e * (hi2_ - lo2_));
    test(hi2_ - e * (hi2_ - lo2_));
  }
  return worst;
}

}  // namespace shields::kernels
