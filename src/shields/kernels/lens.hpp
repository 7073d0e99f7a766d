#pragma once
// Exact geometry of the local packing fraction (MODEL.md §4).
#include <algorithm>
#include <cmath>
#include <numbers>

namespace shields::kernels {

// Area of the intersection of two circles of radii R and r whose centres are d apart (the lens);
// the whole smaller circle when it lies inside the larger one, zero when they are apart.
inline double lens_area(double R, double r, double d) {
  if (d >= R + r) return 0.0;
  const double small = std::min(R, r);
  if (d <= std::abs(R - r)) return std::numbers::pi * small * small;
  const double d2 = d * d, R2 = R * R, r2 = r * r;
  const double cos_a = std::clamp((d2 + R2 - r2) / (2.0 * d * R), -1.0, 1.0);
  const double cos_b = std::clamp((d2 + r2 - R2) / (2.0 * d * r), -1.0, 1.0);
  const double k = (-d + R + r) * (d + R - r) * (d - R + r) * (d + R + r);
  return R2 * std::acos(cos_a) + r2 * std::acos(cos_b) - 0.5 * std::sqrt(std::max(k, 0.0));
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
