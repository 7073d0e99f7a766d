// The Cundall–Strack tangential law (kernels/tangential.hpp) against its closed forms.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>

#include "shields/kernels/tangential.hpp"

using namespace shields::kernels;

namespace {

// 3D cross product, written independently of the kernel's 2D shortcuts.
std::array<double, 3> cross(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

}  // namespace

TEST(Tangential, StickingSpringForceIsMinusStiffnessTimesDisplacement) {
  const TangentialLaw law{120.0, 0.0, 0.5};
  const auto r = tangential_step(law, 100.0, 0.3, 0.01, 0.002);
  EXPECT_FALSE(r.sliding);
  EXPECT_DOUBLE_EQ(r.spring, 0.01 + 0.3 * 0.002);
  EXPECT_DOUBLE_EQ(r.force, -120.0 * r.spring);
}

TEST(Tangential, DampingAddsMinusEtaTimesVelocityWhileSticking) {
  const TangentialLaw law{50.0, 2.0, 1.0};
  const auto r = tangential_step(law, 100.0, -0.4, 0.05, 0.001);
  EXPECT_FALSE(r.sliding);
  EXPECT_DOUBLE_EQ(r.force, -50.0 * (0.05 - 0.4 * 0.001) - 2.0 * (-0.4));
}

TEST(Tangential, SaturatesAtMuTimesNormalForceAndCutsTheSpringBack) {
  for (double damping : {0.0, 3.0}) {
    const TangentialLaw law{200.0, damping, 0.4};
    const double fn = 10.0, vt = 2.0;
    const auto r = tangential_step(law, fn, vt, 0.5, 0.01);  // trial -200*0.52 - ... ≪ -4
    EXPECT_TRUE(r.sliding);
    EXPECT_DOUBLE_EQ(r.force, -0.4 * fn);  // opposes the slip
    // The cut spring holds exactly the Coulomb force: F = -k ξ - η v_t.
    EXPECT_NEAR(-law.stiffness * r.spring - damping * vt, r.force, 1e-13);
    // Re-evaluating without advancing (dt = 0) gives the same force.
    const auto again = tangential_step(law, fn, vt, r.spring, 0.0);
    EXPECT_NEAR(again.force, r.force, 1e-13);
    // Sliding the other way flips the sign.
    EXPECT_DOUBLE_EQ(tangential_step(law, fn, -vt, -0.5, 0.01).force, 0.4 * fn);
  }
}

TEST(Tangential, FrictionlessContactCarriesNoTangentialForce) {
  const TangentialLaw law{200.0, 0.0, 0.0};
  const auto r = tangential_step(law, 10.0, 1.0, 0.2, 0.01);
  EXPECT_EQ(r.force, 0.0);
  EXPECT_EQ(r.spring, 0.0);
}

TEST(Tangential, ConstantDriveFollowsTheClosedFormRampThenThePlateau) {
  // ξ(t) = v t while k v t < μ F_n, then F = -μ F_n and ξ = μ F_n / k.
  const TangentialLaw law{1000.0, 0.0, 0.3};
  const double fn = 20.0, v = 0.05, dt = 1e-4;
  const double t_slip = law.mu * fn / (law.stiffness * v);
  double spring = 0;
  for (int k = 1; k <= 3000; ++k) {
    const auto r = tangential_step(law, fn, v, spring, dt);
    spring = r.spring;
    const double t = k * dt;
    if (t < t_slip * (1 - 1e-9)) {
      EXPECT_NEAR(r.force, -law.stiffness * v * t, 1e-9) << t;
      EXPECT_FALSE(r.sliding);
    } else if (t > t_slip * (1 + 1e-9)) {
      EXPECT_DOUBLE_EQ(r.force, -law.mu * fn) << t;
      EXPECT_NEAR(spring, law.mu * fn / law.stiffness, 1e-15);
    }
  }
}

TEST(Tangential, ContactPointVelocityMatchesRigidBodyKinematics) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    const double angle = 3.2 * u(rng);
    const double nx = std::cos(angle), ny = std::sin(angle);
    const double vix = u(rng), viy = u(rng), vjx = u(rng), vjy = u(rng);
    const double wi = u(rng), wj = u(rng), ai = 0.5 + 0.2 * u(rng), aj = 0.6 + 0.2 * u(rng);
    // Contact point velocities v + ω ẑ × b with branch vectors b_i = -a_i n̂, b_j = +a_j n̂.
    const auto ci = cross({0, 0, wi}, {-ai * nx, -ai * ny, 0});
    const auto cj = cross({0, 0, wj}, {aj * nx, aj * ny, 0});
    const double rel_x = vix + ci[0] - (vjx + cj[0]), rel_y = viy + ci[1] - (vjy + cj[1]);
    const double tx = -ny, ty = nx;
    EXPECT_NEAR(tangential_velocity(nx, ny, vix - vjx, viy - vjy, wi, ai, wj, aj),
                rel_x * tx + rel_y * ty, 1e-14);
    // Power balance: the tangential force F t̂ on i (−F t̂ on j) at the contact point, with the
    // torques τ = b × F, does work F v_t on the pair.
    const double f = u(rng);
    const auto ti = cross({-ai * nx, -ai * ny, 0}, {f * tx, f * ty, 0});
    const auto tj = cross({aj * nx, aj * ny, 0}, {-f * tx, -f * ty, 0});
    EXPECT_NEAR(ti[2], -ai * f, 1e-15);  // τ_i = -a_i F_t
    EXPECT_NEAR(tj[2], -aj * f, 1e-15);  // τ_j = -a_j F_t
    const double power = f * tx * (vix - vjx) + f * ty * (viy - vjy) + ti[2] * wi + tj[2] * wj;
    EXPECT_NEAR(power, f * tangential_velocity(nx, ny, vix - vjx, viy - vjy, wi, ai, wj, aj),
                1e-14);
  }
}

TEST(Tangential, RigidRotationOfTwoTouchingDisksDoesNotSlip) {
  // Two overlapping disks rotating together at Ω about any point: relative velocity Ω ẑ × (r n̂),
  // spins Ω; with arms that split the centre distance r, the contact point does not slip.
  const double omega = 0.7, r = 1.15, ai = r * 1.0 / 2.4, aj = r * 1.4 / 2.4;
  const double nx = 0.6, ny = 0.8;
  const double dvx = -omega * r * ny, dvy = omega * r * nx;
  EXPECT_NEAR(tangential_velocity(nx, ny, dvx, dvy, omega, ai, omega, aj), 0.0, 1e-15);
}

TEST(Tangential, DiskInertiaAndCriticalDamping) {
  EXPECT_DOUBLE_EQ(disk_inertia(2.0, 1.4), 2.0 * 1.96 / 8.0);
  // ζ = 1 is critical: η = 2 sqrt(k m_t).
  EXPECT_DOUBLE_EQ(tangential_damping(1.0, 300.0, 3.0 / 1.0 + 3.0 / 2.0),
                   2.0 * std::sqrt(300.0 / 4.5));
  EXPECT_DOUBLE_EQ(tangential_energy(TangentialLaw{300.0, 0, 0}, 0.1), 1.5);
}
