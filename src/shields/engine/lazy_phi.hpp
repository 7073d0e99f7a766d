#pragma once
// φ only where it changes (model.phi_tolerance > 0; docs/model.md §4, "φ tolerance").
//
// φ_i enters only the drag, through u_i = v0 f(φ_i). With a tolerance ε > 0 the engine keeps, for
// every grain, the φ_i of its last evaluation and a bound β_i on how far the exact φ_i can have
// moved since: the lens area A(R_i, r_j, d) changes with the pair distance d at the rate of its
// chord, at most 2 min(R_i, r_j), and the drift changes d in one step by at most
// |v_i − v_j| dt, so with the φ area a_i = π R_i² (the empty-wall rule)
//   β_i += Σ_j 2 min(R_i, r_j) / a_i · (|v_x,i − v_x,j| + |v_y,i − v_y,j|) dt,
// over every pair of the φ list (range + skin: a pair outside it is beyond the φ range until the
// next build). When β_i passes ε, φ_i is evaluated again (and β_i = 0); so |φ_i,used − φ_i| ≤ β_i
// ≤ ε at every step, and the drag sees u_i within a relative b ε. The contacts stay exact: the
// force pass runs on a contact list beside the φ list, as the contact-only model does.
//
// The φ rows are full (each pair in both grains' rows) so that one grain is evaluated alone. Where
// a step would re-evaluate more than a third of the grains (a flowing or vibrating bed: the bound
// sums path lengths), every φ_i is evaluated instead from the half list, as the exact model does,
// for the next 1, 2, 4, ... 64 steps without the bound (φ is then exact, so the bounds are 0),
// until a step's bounds pass the test again: a bed in motion costs about what the exact model
// costs, a bed at rest what the contact-only model costs.
#include <cstdint>
#include <vector>

#include "shields/engine/neighbors.hpp"
#include "shields/engine/pair_loop.hpp"
#include "shields/engine/state.hpp"
#include "shields/kernels/lens_phi.hpp"

namespace shields {

class LazyPhi {
 public:
  // The lens sum's evaluators (tables or the closed form) and the per-species areas.
  struct Geometry {
    kernels::LensPhi<true> tables;
    kernels::LensPhi<false> exact;
    bool use_tables = true;
    double phi_area[2] = {};  // π R_s²
    double own_area[2] = {};  // π D_s² / 4
  };

  // The Geometry's lens views point into the Simulation's tables: it is made per call.
  void configure(double tolerance, const Geometry& g);
  double tolerance() const { return tolerance_; }

  // The full rows of the half φ list `half` (grains in the list's order).
  void set_rows(const NeighborList& half, std::size_t n);

  // Every φ_i at the current positions into phi; every bound reset.
  void evaluate_all(const State& s, double* phi, const Geometry& g);
  // The exact φ_i at the current positions into out, leaving the bounds as they are.
  void exact(const State& s, double* out, const Geometry& g) const;
  // After a drift by dt at the state's velocities: every bound grows by its step's increment and
  // each φ_i whose bound passes the tolerance is evaluated again; updated() lists them, or
  // all_updated() says that every φ_i was (`half` is the half φ list the rows came from).
  void advance(const State& s, double dt, double* phi, const Geometry& g, const PairSource& half);
  const std::vector<std::uint32_t>& updated() const { return updated_; }
  bool all_updated() const { return all_updated_; }

  // The bounds in the grains' order (checkpoints), and their permutation with a re-sort.
  const std::vector<double>& bounds() const { return bound_; }
  void set_bounds(std::vector<double> b) { bound_ = std::move(b); }
  // The every-grain mode: steps left in it, and the length of the next one (checkpoints).
  std::int64_t full_steps_left() const { return full_left_; }
  std::int64_t backoff() const { return backoff_; }
  void set_mode(std::int64_t full_left, std::int64_t backoff);
  static constexpr std::int64_t max_backoff = 64;
  void permute(const std::vector<std::uint32_t>& order);

  // Threads of the bound, the evaluations of the grains due and the every-grain mode (OpenMP).
  // Each φ_i and β_i is one grain's own sum, so the bits do not depend on the count, except in
  // the every-grain mode: one thread evaluates it from the half list (each pair once, the exact
  // model's sum), several from the half list in one block per thread (the bits then depend on
  // the count).
  void set_threads(int threads) { threads_ = threads > 1 ? threads : 1; }

  // φ_i evaluations since construction (benchmarks: the fraction of grains re-evaluated).
  std::int64_t evaluations() const { return evaluations_; }

 private:
  // The full rows as a source of the one pair loop (engine/pair_loop.hpp).
  PairSource rows(const State& s) const;
  // φ_i of grains[0 .. count) (null: grains 0 .. count) from their full rows into phi.
  void phi_of(const State& s, const std::uint32_t* grains, std::size_t count, double* phi,
              const Geometry& g) const;
  template <bool Table>
  void phi_of_rows(const State& s, const std::uint32_t* grains, std::size_t count, double* phi,
                   const kernels::LensPhi<Table>& lens, const Geometry& g) const;
  // Every φ_i from the half list: in one pass with one thread, in blocks with several.
  void evaluate_every(const State& s, double* phi, const Geometry& g, const PairSource& half);

  double tolerance_ = 0;
  double chord_[4] = {};  // 2 min(R_si, r_sj) / a_si
  std::vector<std::uint32_t> start_, nb_;
  std::vector<std::uint8_t> image_;  // empty when every entry is the minimum image
  std::vector<double> bound_, step_x_, step_y_, scratch_;
  std::vector<std::uint32_t> updated_;
  std::vector<std::uint8_t> due_;
  std::vector<double> block_sums_;  // evaluate_every with threads: one copy of the sums per block
  int threads_ = 1;
  bool all_updated_ = false;
  std::int64_t full_left_ = 0, backoff_ = 1;
  std::int64_t evaluations_ = 0;
};

}  // namespace shields
