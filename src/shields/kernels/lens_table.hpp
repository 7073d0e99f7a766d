#pragma once
// Fast path for the lens area of docs/model.md §4: piecewise polynomials, fitted at construction to
// the closed form (evaluated in long double), for one fixed pair of radii (R, r).
//
// Variable: the squared centre distance r2 = d², so that the caller needs no sqrt(r2). With
// lo = |R - r|, hi = R + r and k(r2) = (hi² - r2)(r2 - lo²) (= 4 d² y², y the half-chord):
//   outer half of [lo², hi²]:  A = sqrt(hi² - r2) · P_p(t)
//   inner half:                A = π min(R, r)² + sqrt(r2 - lo²) · P_p(t)
// A(d) behaves as (hi - d)^{3/2} at the outer tangency and as π r² - c (d - lo)^{3/2} at the inner
// one; once that square-root factor is taken out, what is left is analytic in r2 on each half (its
// only singularities are at r2 = 0 and at the other end), so degree-7 polynomials in the local
// variable t in [-1, 1] of `pieces` uniform pieces converge geometrically. One sqrt per lens.
// The constructor doubles the number of pieces until a dense check against the closed form gives
// an absolute error below `abs_tol` · π min(R, r)²; tests/kernels/test_lens_table.cpp bounds the
// error independently against kernels::lens_area (which stays the reference).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace shields::kernels {

// What an evaluation reads of a table, in one cache line: the pair loop holds one per species
// pair (kernels/lens_phi.hpp) instead of reaching through the table object and its vector. Valid
// while the table it was made from (LensTable::view) lives and is not modified.
struct alignas(64) LensView {
  double lo2 = 0, hi2 = 0, inv_width = 0, full = 0;
  const double* coef = nullptr;
  int last = 0, half = 0;  // last piece, first outer piece

  // Lens area at squared distance r2 (= lens_area(R, r, sqrt(r2)) to the fitted accuracy).
  double operator()(double r2) const {
    if (r2 >= hi2) return 0.0;
    if (r2 <= lo2) return full;
    const double u = (r2 - lo2) * inv_width;
    const int p = std::min(static_cast<int>(u), last);
    const double t = 2.0 * (u - static_cast<double>(p)) - 1.0;
    double base, arg;  // the inner half: π min(R, r)² + sqrt(r2 - lo²) P; the outer: sqrt(hi² - r2) P
    if (p < half) {
      base = full;
      arg = r2 - lo2;
    } else {
      base = 0.0;
      arg = hi2 - r2;
    }
    const double s = std::sqrt(arg);
    const double* c = coef + static_cast<std::size_t>(p) * 8;
    double P = c[7];
    P = P * t + c[6];
    P = P * t + c[5];
    P = P * t + c[4];
    P = P * t + c[3];
    P = P * t + c[2];
    P = P * t + c[1];
    P = P * t + c[0];
    return base + s * P;
  }
};

class LensTable {
 public:
  static constexpr int degree = 7;
  static constexpr int ncoef = degree + 1;  // one 64-byte cache line per piece

  LensTable() = default;
  // Fits the table for radii R and r. abs_tol is relative to the small circle's area.
  LensTable(double R, double r, double abs_tol = 2e-16);
  // The same table, fitted once per process for each (R, r, abs_tol) (a fit takes ~5 ms).
  static const LensTable& cached(double R, double r, double abs_tol = 2e-16);

  LensView view() const {
    return LensView{lo2_, hi2_, inv_width_, full_, coef_.data(), pieces_ - 1, half_};
  }
  // Lens area at squared distance r2 (= lens_area(R, r, sqrt(r2)) to the fitted accuracy).
  double operator()(double r2) const { return view()(r2); }

  int pieces() const { return pieces_; }
  double max_fit_error() const { return max_error_; }  // absolute, from the constructor's check
  double lo2() const { return lo2_; }
  double hi2() const { return hi2_; }

 private:
  void fit(int pieces);
  double check() const;  // largest absolute error on a dense sample

  double R_ = 0, r_ = 0;
  double lo2_ = 0, hi2_ = 0, inv_width_ = 0, full_ = 0;
  int pieces_ = 0, half_ = 0;
  double max_error_ = 0;
  std::vector<double> coef_;
};

// Lens area in long double (the closed form of kernels::lens_area with more digits), used to fit
// the tables and by the tests.
long double lens_area_long(long double R, long double r, long double d);

}  // namespace shields::kernels
