#pragma once
// Contact and wall laws (MODEL.md §3): harmonic, undamped, frictionless.
//   grain-grain: F_ij = K (1 - r/D_ij) n_ij for r < D_ij
//   wall:        F    = K (1 - 2 y / D_i) y_hat for y < D_i / 2 (the mirror-image contact)
namespace shields::kernels {

// Magnitude of the repulsive contact force at centre distance r (zero when apart).
inline double contact_force(double stiffness, double d_ij, double r) {
  return r < d_ij ? stiffness * (1.0 - r / d_ij) : 0.0;
}

// Elastic energy stored in a contact: U = K D_ij / 2 (1 - r/D_ij)^2, so that -dU/dr = F.
inline double contact_energy(double stiffness, double d_ij, double r) {
  if (r >= d_ij) return 0.0;
  double s = 1.0 - r / d_ij;
  return 0.5 * stiffness * d_ij * s * s;
}

// Upward wall force on a grain of diameter d at height y.
inline double wall_force(double stiffness, double d, double y) {
  return y < 0.5 * d ? stiffness * (1.0 - 2.0 * y / d) : 0.0;
}

// Wall energy U = K (d/4) (1 - 2y/d)^2, so that -dU/dy = wall_force.
inline double wall_energy(double stiffness, double d, double y) {
  if (y >= 0.5 * d) return 0.0;
  double s = 1.0 - 2.0 * y / d;
  return 0.25 * stiffness * d * s * s;
}

}  // namespace shields::kernels
