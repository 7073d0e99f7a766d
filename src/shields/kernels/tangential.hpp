#pragma once
// Tangential contact law (docs/model.md, "Friction"): a Cundall–Strack linear spring with a
// Coulomb limit and optional viscous damping, for two disks (or a disk and the wall).
//
// Geometry (2D): n̂ is the unit normal from j to i, t̂ = (−n_y, n_x) the tangent. The relative
// tangential velocity of i's contact point with respect to j's is
//     v_t = (v_i − v_j)·t̂ − (ω_i a_i + ω_j a_j)
// with a_i, a_j the branch lengths from each centre to the contact point (`tangential_velocity`).
// The spring ξ is the accumulated tangential displacement of the contact, kept as its component
// along t̂: in 2D that is the spring rotated with the contact into the current tangent line at
// its full length. One step of length dt gives
//     ξ* = ξ + v_t dt,  F* = −k_t ξ* − η_t v_t,
//     |F*| ≤ μ F_n: F_t = F*, ξ ← ξ* (sticking)
//     |F*| > μ F_n: F_t = μ F_n F*/|F*|, ξ ← −(F_t + η_t v_t)/k_t (sliding: the spring is cut
//                   back to the length that holds exactly the Coulomb force)
// F_t t̂ is the force on i (−F_t t̂ on j); the torques are τ_i = −a_i F_t and τ_j = −a_j F_t.
#include <cmath>

namespace shields::kernels {

// Per contact type (species pair, or species and wall).
struct TangentialLaw {
  double stiffness = 0;  // k_t, force per length
  double damping = 0;    // η_t, force per velocity
  double mu = 0;         // Coulomb coefficient
};

// What a contact remembers between steps.
struct TangentialHistory {
  double spring = 0;  // ξ, length along t̂
  double force = 0;   // F_t of the last step (reused when forces are recomputed without a step)
  bool operator==(const TangentialHistory&) const = default;
};

struct TangentialResult {
  double force;  // F_t, along t̂, on i
  double spring; // updated ξ
  bool sliding;
};

// Relative tangential velocity of the contact point of i with respect to that of j.
inline double tangential_velocity(double nx, double ny, double dvx, double dvy, double omega_i,
                                  double arm_i, double omega_j, double arm_j) {
  return -ny * dvx + nx * dvy - (omega_i * arm_i + omega_j * arm_j);
}

// One step of the spring: pure function of the law, the normal force magnitude (≥ 0), v_t,
// the spring before the step and the step length (dt = 0 re-evaluates without advancing).
inline TangentialResult tangential_step(const TangentialLaw& law, double normal_force, double v_t,
                                        double spring, double dt) {
  const double xi = spring + v_t * dt;
  const double trial = -law.stiffness * xi - law.damping * v_t;
  const double limit = law.mu * normal_force;
  if (std::abs(trial) <= limit) return {trial, xi, false};
  const double f = std::copysign(limit, trial);
  return {f, -(f + law.damping * v_t) / law.stiffness, true};
}

// Elastic energy of the spring, ½ k_t ξ².
inline double tangential_energy(const TangentialLaw& law, double spring) {
  return 0.5 * law.stiffness * spring * spring;
}

// Moment of inertia of a uniform disk of mass m and diameter d: m d² / 8.
inline double disk_inertia(double mass, double diameter) { return mass * diameter * diameter / 8.0; }

// η_t of a damping ratio ζ for the tangential oscillator of a contact whose inverse effective
// tangential mass is 1/m_t = Σ (1/m + a²/I) over its bodies (3/m for a disk touched at its rim):
// η_t = 2 ζ sqrt(k_t m_t).
inline double tangential_damping(double ratio, double stiffness, double inverse_mass) {
  return 2.0 * ratio * std::sqrt(stiffness / inverse_mass);
}

}  // namespace shields::kernels
