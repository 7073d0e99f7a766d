#pragma once
// A one-dimensional, steady, mixing-length fluid column driven by a shear stress τ from above and
// coupled to the grains by their drag (docs/model.md, "Coupled fluid"). No dependency on the
// engine: the engine feeds it grains (height, radius, drag coefficient, velocity) and reads u(y).
//
// Momentum balance at steady state: the fluid shear stress at height y is τ minus the drag the
// grains above y take from the fluid,
//   τ_f(y) = ρ_f (ν + l² |du/dy|) du/dy = τ − ∫_y^∞ F_x dy',   u(0) = 0,
// with the mixing length l(y) = κ ∫_0^y max(0, 1 − φ(y')/φ_max) dy' (plain), optionally damped
// near the wall by van Driest's factor 1 − exp(−y⁺/A), y⁺ = (l/κ) u*/ν, u* = sqrt(τ/ρ_f).
//
// Grid: faces y_k = k h (k = 0..N), cells between them; u lives on the faces, φ and τ_f in the
// cells. A grain at y in [y_j, y_j+1), y = y_j + w h, feels u(y) = (1 − w) u_j + w u_j+1 and gives
// its drag force to faces j and j+1 with the same weights, so grains and fluid exchange exactly
// opposite momentum. With the drag of grain i linear in u, f_i = b_i (u(y_i) − v_i), the discrete
// balance of face k (per unit width W),
//   τ_k − τ_k−1 = (1/W) Σ_i w_ik f_i     (τ_N ≡ τ, the stress applied at the top face),
// is a tridiagonal nonlinear system in u_1..u_N, solved by Newton's method with a backtracking
// line search (the Jacobian is minus a symmetric positive definite tridiagonal matrix) up to the
// highest face a grain couples to; above it the stress is τ and u follows by the closed form
// below. With the drag implicit in u the solve is stable however dense the bed.
//
// Without grains, or for a given drag, the stress is known at every cell and the balance is, cell
// by cell, a quadratic in du/dy with the closed-form root du/dy = 2S / (ν + sqrt(ν² + 4 l² |S|)),
// S = τ_f/ρ_f: integrate_given_stress().
// Above the top face there are no grains: the stress is τ and l grows as κ y, and u follows the
// closed form of the plain mixing length (velocity()).
#include <cstddef>
#include <string_view>
#include <vector>

namespace shields {

enum class MixingLength { Plain, VanDriest };

struct FluidColumnParams {
  double spacing = 0.1;     // h, D_s
  std::size_t cells = 400;  // N
  double density = 1;       // ρ_f (mass per unit area in 2D)
  double viscosity = 0.01;  // ν, kinematic (D_s V_s)
  double kappa = 0.41;
  double phi_max = 0.84;
  MixingLength mixing = MixingLength::Plain;
  double van_driest_a = 26;
  double width = 1;  // W: the drag of the grains is spread over it
};

class FluidColumn {
 public:
  FluidColumn() = default;
  explicit FluidColumn(const FluidColumnParams& p);

  const FluidColumnParams& params() const { return p_; }
  double height() const { return static_cast<double>(p_.cells) * p_.spacing; }

  // Grains of the next solve. begin_grains() clears them; add_solid(y, r) adds the area of a disk
  // of radius r centred at height y to the cells it overlaps (exactly, by circular segments), and
  // finish_solid() turns the areas into the solid fraction φ of each cell. add_drag(y, b, v) adds
  // a grain whose drag on the fluid is −b (u(y) − v). Grains at or above the top face are left
  // out (the column's stress is τ there).
  void begin_grains();
  void add_solid(double y, double radius);
  void finish_solid();
  void add_drag(double y, double b, double v);

  // Newton solve of the steady balance at applied stress tau, from the current u (a zero u starts
  // from the grain-free closed form). Returns the number of Newton iterations; throws
  // NumericalError if it does not converge.
  int solve(double tau);
  // The closed form for a stress known in every cell (stress[c], c = 0..N-1): u from u_0 = 0.
  void integrate_given_stress(const std::vector<double>& stress);

  // Fluid velocity at height y (0 below the wall; the closed-form extension above the top).
  double velocity(double y) const;
  // The shear rate |du/dy| and the mixing length ℓ at height y, for the turbulent fluctuations
  // (docs/model.md "Turbulent fluctuations"): of the cell holding y (ℓ at its centre,
  // du/dy = (u_j+1 − u_j)/h); above the column, of the closed form at stress τ with
  // ℓ = ℓ(H) + κ (y − H); 0 at and below the wall.
  void shear_at(double y, double& shear, double& mixing) const;
  // Solid fraction of the cell holding y (0 outside the column).
  double solid_fraction(double y) const;

  // Mixing length at the centre of cell c, and the fluid shear stress of cell c from u.
  double mixing_length(std::size_t c) const { return l_[c]; }
  double fluid_stress(std::size_t c) const;
  // Drag force per unit width the grains take from the fluid at and above face k, Σ_{m>=k} F_m,
  // F_m the drag at face m in the last solve (the grain-borne stress just below y_k).
  double grain_stress_above(std::size_t k) const;
  // At height y: the fluid stress of the cell holding y and the grain-borne stress above that
  // cell (their sum is τ at convergence); τ and 0 above the column.
  double fluid_stress_at(double y) const;
  double grain_stress_at(double y) const;
  double applied_stress() const { return tau_; }

  // State (checkpoints): u at the faces, φ in the cells, the face drag F and the stress τ of the
  // last solve.
  const std::vector<double>& face_velocity() const { return u_; }
  const std::vector<double>& cell_solid_fraction() const { return phi_; }
  const std::vector<double>& face_drag() const { return drag_; }
  void restore(std::vector<double> u, std::vector<double> phi, std::vector<double> drag,
               double tau);

 private:
  void update_mixing_length(double tau);
  // Residual R_k (k = 1..top, index k) of the discrete balance at u, with the stress τ applied
  // above face `top`; returns max |R_k|.
  double residual(const std::vector<double>& u, std::vector<double>& r, std::size_t top) const;
  void newton_direction(std::size_t top);
  double cell_stress(std::size_t c, double g) const;

  FluidColumnParams p_;
  double tau_ = 0;
  std::vector<double> u_;             // faces 0..N
  std::vector<double> phi_, area_;    // cells 0..N-1
  std::vector<double> l_;             // mixing length at cell centres
  double l_top_ = 0;                  // mixing length at the top face
  std::vector<double> drag_;          // F_k of the last solve, faces 0..N
  std::vector<double> gd_, go_, pv_;  // drag matrix (diagonal, super-diagonal) and b v terms, faces
  // Newton scratch.
  std::vector<double> r_, trial_, sub_, diag_, sup_, du_;
};

// Closed-form u⁺(y⁺) of the plain mixing length l = κ y at constant stress (wall units):
//   u⁺ = (1/κ) [asinh(2κy⁺) − 2κy⁺ / (1 + sqrt(1 + 4κ²y⁺²))],
// linear (u⁺ = y⁺) near the wall, (1/κ) ln y⁺ + (ln(4κ) − 1)/κ far from it.
double plain_mixing_length_velocity(double y_plus, double kappa);

}  // namespace shields
