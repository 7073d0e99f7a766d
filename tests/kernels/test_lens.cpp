#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>

#include "shields/kernels/contact.hpp"
#include "shields/kernels/lens.hpp"

using namespace shields::kernels;

namespace {

double adaptive_simpson(const std::function<double(double)>& f, double a, double b, double fa,
                        double fm, double fb, double whole, double tol, int depth) {
  const double m = 0.5 * (a + b), lm = 0.5 * (a + m), rm = 0.5 * (m + b);
  const double flm = f(lm), frm = f(rm);
  const double left = (m - a) / 6 * (fa + 4 * flm + fm), right = (b - m) / 6 * (fm + 4 * frm + fb);
  if (depth <= 0 || std::abs(left + right - whole) < 15 * tol)
    return left + right + (left + right - whole) / 15;
  return adaptive_simpson(f, a, m, fa, flm, fm, left, tol / 2, depth - 1) +
         adaptive_simpson(f, m, b, fm, frm, fb, right, tol / 2, depth - 1);
}

double integrate(const std::function<double(double)>& f, double a, double b) {
  if (b <= a) return 0;
  const double fa = f(a), fb = f(b), fm = f(0.5 * (a + b));
  return adaptive_simpson(f, a, b, fa, fm, fb, (b - a) / 6 * (fa + 4 * fm + fb), 1e-13, 40);
}

// Intersection area by quadrature over x of the overlap of the two vertical chords.
double lens_by_quadrature(double R, double r, double d) {
  auto chord = [&](double x) {
    const double h1 = R * R - x * x, h2 = r * r - (x - d) * (x - d);
    if (h1 <= 0 || h2 <= 0) return 0.0;
    return 2.0 * std::min(std::sqrt(h1), std::sqrt(h2));
  };
  const double lo = std::max(-R, d - r), hi = std::min(R, d + r);
  if (hi <= lo) return 0.0;
  const double xs = std::clamp((d * d + R * R - r * r) / (2 * d), lo, hi);  // chords equal here
  return integrate(chord, lo, xs) + integrate(chord, xs, hi);
}

}  // namespace

TEST(Lens, MatchesQuadratureOverTheWholeRange) {
  const double radii[][2] = {{1.9, 0.5}, {1.9, 0.7}, {2.1, 0.5}, {2.1, 0.7}, {1.0, 1.0}};
  for (const auto& rr : radii) {
    const double R = rr[0], r = rr[1];
    for (double d = 0.02; d < R + r + 0.1; d += 0.037) {
      const double exact = lens_area(R, r, d);
      const double numeric = d <= std::abs(R - r) ? std::numbers::pi * std::min(R, r) * std::min(R, r)
                                                  : lens_by_quadrature(R, r, d);
      EXPECT_NEAR(exact, numeric, 1e-8 * std::numbers::pi * r * r) << "R=" << R << " r=" << r
                                                                     << " d=" << d;
    }
  }
}

TEST(Lens, Limits) {
  const double R = 1.9, r = 0.7;
  EXPECT_EQ(lens_area(R, r, R + r), 0.0);          // tangent from outside
  EXPECT_EQ(lens_area(R, r, R + r + 1.0), 0.0);    // disjoint
  // Near tangency the lens is a thin sliver of area (4 sqrt(2)/3) sqrt(R r/(R+r)) h^{3/2}.
  for (double h : {1e-3, 1e-6, 1e-9}) {
    const double sliver = 4 * std::sqrt(2.0) / 3 * std::sqrt(R * r / (R + r)) * std::pow(h, 1.5);
    EXPECT_NEAR(lens_area(R, r, R + r - h), sliver, 2e-3 * sliver) << "h=" << h;
  }
  EXPECT_DOUBLE_EQ(lens_area(R, r, 0.3), std::numbers::pi * r * r);  // contained
  EXPECT_DOUBLE_EQ(lens_area(R, r, R - r), std::numbers::pi * r * r);  // internally tangent
  EXPECT_NEAR(lens_area(R, r, R - r + 1e-9), std::numbers::pi * r * r, 1e-7);
  EXPECT_NEAR(lens_area(R, r, 1.0), lens_area(r, R, 1.0), 1e-14);  // symmetric in the radii
}

TEST(Lens, CircleAboveWall) {
  const double R = 1.9;
  EXPECT_DOUBLE_EQ(circle_area_above_wall(R, 2.0), std::numbers::pi * R * R);
  EXPECT_NEAR(circle_area_above_wall(R, 0.0), 0.5 * std::numbers::pi * R * R, 1e-12);
  EXPECT_EQ(circle_area_above_wall(R, -2.0), 0.0);
  // Against quadrature of the chord widths above y = 0.
  const double h = 0.5;
  auto width = [&](double y) {
    const double u = R * R - (y - h) * (y - h);
    return u > 0 ? 2 * std::sqrt(u) : 0.0;
  };
  EXPECT_NEAR(circle_area_above_wall(R, h), integrate(width, 0.0, h + R), 1e-9);
}

TEST(Contact, ForceAndEnergy) {
  const double K = 5000, d = 1.2;
  EXPECT_EQ(contact_force(K, d, 1.2), 0.0);
  EXPECT_EQ(contact_force(K, d, 1.3), 0.0);
  EXPECT_DOUBLE_EQ(contact_force(K, d, 1.1), K * (1 - 1.1 / 1.2));
  // -dU/dr equals the force (central difference).
  const double r = 1.15, h = 1e-6;
  EXPECT_NEAR(-(contact_energy(K, d, r + h) - contact_energy(K, d, r - h)) / (2 * h),
              contact_force(K, d, r), 1e-5);
  EXPECT_NEAR(-(wall_energy(K, 1.4, 0.6 + h) - wall_energy(K, 1.4, 0.6 - h)) / (2 * h),
              wall_force(K, 1.4, 0.6), 1e-5);
  EXPECT_DOUBLE_EQ(wall_force(K, 1.4, 0.6), K * (1 - 2 * 0.6 / 1.4));
  EXPECT_EQ(wall_force(K, 1.4, 0.7), 0.0);
}
