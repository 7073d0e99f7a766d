#pragma once
// Exact geometry of the local packing fraction (docs/model.md §4).
#include <algorithm>
#include <cmath>
#include <numbers>

namespace shields::kernels {

// x - sin(x) for x in [0, 2 pi], without the cancellation of the direct form at small x.
inline double x_minus_sin(double x) {
  if (x < 0.5) {
    const double x2 = x * x;
    // x^3/3! - x^5/5! + ... - x^15/15!: truncation below 1e-18 relative for x < 0.5.
    return x * x2 *
           (1.0 / 6 - x2 * (1.0 / 120 - x2 * (1.0 / 5040 - x2 * (1.0 / 362880 -
            x2 * (1.0 / 39916800 - x2 * (1.0 / 6227020800.0 - x2 / 1307674368000.0))))));
  }
  return x - std::sin(x);
}

// Area of the intersection of two circles of radii R and r whose centres are d apart (the lens);
// the whole smaller circle when it lies inside the larger one, zero when they are apart.
// Written as two circular segments whose half-angles come from atan2 of the triangle's height, so
// that the result keeps full relative precision down to tangency (the textbook acos form loses it).
inline double lens_area(double R, double r, double d) {
  if (d >= R + r) return 0.0;
  const double small = std::min(R, r);
  if (d <= std::abs(R - r)) return std::numbers::pi * small * small;
  const double d2 = d * d, R2 = R * R, r2 = r * r;
  const double k = (R + r - d) * (d + R - r) * (d - R + r) * (d + R + r);
  const double h = std::sqrt(std::max(k, 0.0));  // 2 d times the height of the centre triangle
  const double alpha = std::atan2(h, d2 + R2 - r2);  // half-angle of the chord seen from centre R
  const double beta = std::atan2(h, d2 + r2 - R2);   // ... and from centre r
  return 0.5 * (R2 * x_minus_sin(2.0 * alpha) + r2 * x_minus_sin(2.0 * beta));
}

// Area of the part of a circle of radius R whose centre is at height h that lies above y = 0.
inline double circle_area_above_wall(double R, double h) {
  if (h >= R) return std::numbers::pi * R * R;
  if (h <= -R) return 0.0;
  // Segment below the line y = 0, at signed distance h from the centre.
  const double below = R * R * std::acos(h / R) - h * std::sqrt(R * R - h * h);
  return std::numbers::pi * R * R - below;
}

}  // namespace shields::kernels
