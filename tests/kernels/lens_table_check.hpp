#pragma once
// The lens tables against the closed form over the whole range of d (docs/model.md §4), for one
// size ratio: tests/kernels/test_lens_table.cpp over a spread of ratios, tests/model/ at the
// model's own.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "shields/kernels/lens.hpp"
#include "shields/kernels/lens_table.hpp"

namespace shields::kernels::test {

// Distances covering [0, R + r + 0.2]: a dense uniform grid plus geometric approaches to both
// tangencies (|R - r| and R + r) from either side.
inline std::vector<double> sample_distances(double R, double r) {
  std::vector<double> d;
  const double lo = std::abs(R - r), hi = R + r;
  const int dense = 400000;
  for (int k = 0; k <= dense; ++k) d.push_back((hi + 0.2) * k / dense);
  for (double e = 1e-1; e > 1e-15; e *= 0.5) {
    for (double end : {lo, hi}) {
      d.push_back(end - e);
      d.push_back(end + e);
    }
  }
  d.push_back(lo);
  d.push_back(hi);
  d.push_back(std::nextafter(hi, 0.0));
  d.push_back(std::nextafter(lo, 10.0));
  return d;
}

// docs/model.md §4: a fast path must keep the relative error of φ below 1e-9 over the whole range of
// d. φ_i = (π D_i²/4 + Σ_j A_ij) / area_i with area_i <= π R_i², so an absolute error δ per lens
// gives a relative error of φ below N δ / (π D_i²/4) for N lenses. We bound δ itself far tighter
// (a few units in the last place of π r², the accuracy of the closed form), which the engine
// tests that compare φ to 1e-13 rely on.
inline void expect_tables_match_closed_form(double size_ratio) {
  const double diam[2] = {1.0, size_ratio};
  for (int si = 0; si < 2; ++si)
    for (int sj = 0; sj < 2; ++sj) {
      const double R = 0.5 * diam[si] + diam[1], r = 0.5 * diam[sj];
      const LensTable table(R, r);
      const double full = std::numbers::pi * std::min(R, r) * std::min(R, r);
      const double own = 0.25 * std::numbers::pi * diam[si] * diam[si];
      double worst = 0, worst_d = 0;
      for (double d : sample_distances(R, r)) {
        const double err = std::abs(table(d * d) - lens_area(R, r, d));
        if (err > worst) worst = err, worst_d = d;
      }
      // Relative error of φ for a grain with (an upper bound of) 64 lenses in its circle.
      const double phi_rel = 64 * worst / own;
      EXPECT_LT(phi_rel, 1e-9);
      EXPECT_LT(worst, 8e-15 * full) << "size ratio " << size_ratio << " R=" << R << " r=" << r
                                     << " worst at d=" << worst_d;
      EXPECT_LT(table.max_fit_error(), 1e-15 * full);
      std::printf("size ratio %.1f, R = %.2f, r = %.2f: %d pieces, max |error| %.2e "
                  "(%.2e of pi r^2)\n",
                  size_ratio, R, r, table.pieces(), worst, worst / full);
    }
}

}  // namespace shields::kernels::test
