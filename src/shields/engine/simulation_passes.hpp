#pragma once
// The engine's force passes, shared by the serial step (simulation.cpp) and the threaded policy
// (simulation_threads.cpp): which pair laws a model runs (with_pair_config), the force pass of a
// configuration (with_force_pass: the contact, the lens areas when φ is summed in the pass, the
// tangential law), and the per-grain operators that end a row (GrainFinish). Internal to engine/.
#include <cstdint>

#include "shields/engine/simulation.hpp"
#include "shields/kernels/tangential_contact.hpp"
#include "shields/kernels/wall.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace shields {

namespace engine_detail {

// A list's image numbers for the pair loop: null when every pair has one image (the usual bed).
inline const std::uint8_t* images_of(const NeighborList& list) {
  return list.images().empty() ? nullptr : list.images().data();
}

inline int team_rank() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}
inline int team_size() {
#ifdef _OPENMP
  return omp_get_num_threads();
#else
  return 1;
#endif
}

}  // namespace engine_detail

template <bool WithPhi, PhiWall Wall, bool Friction>
struct Simulation::GrainFinish {
  static constexpr bool with_phi = WithPhi;
  const Simulation& sim;
  const double* y;
  const std::uint8_t* species;
  double* fy;
  double* phi;
  // Friction: the Coulomb wall's tangential force and torque on grain i.
  double* fx = nullptr;
  double* tq = nullptr;
  kernels::TangentialHistory* wall_history = nullptr;
  int operator()(std::size_t i) const {
    const int s = species[i];
    const double yi = y[i], d = sim.diameter_[s];
    int contacts = 0;
    if (kernels::touches_wall(d, yi)) {
      fy[i] += kernels::wall_force(sim.contact_.K, d, yi);
      contacts = 1;
    }
    if constexpr (Friction) {
      if (sim.wall_coulomb_) {
        kernels::TangentialHistory& h = wall_history[i];
        if (!kernels::touches_wall(d, yi)) {
          h = {};
        } else {
          const double f = kernels::wall_tangential(
              sim.wall_law_[s], sim.contact_.K, d, yi, sim.state_.vx[i], sim.state_.vy[i],
              sim.state_.omega[i], h, sim.history_dt_);
          fx[i] -= f;
          tq[i] -= yi * f;
        }
      }
    }
    fy[i] -= sim.mass_[s] * sim.gravity_;
    if constexpr (WithPhi) phi[i] = sim.normalised_phi(Wall, phi[i], s, yi);
    return contacts;
  }
};

// The lens evaluator over this simulation's tables (made per pass: its views point into *this,
// which may move).
template <bool Table>
kernels::LensPhi<Table> Simulation::lens_phi() const {
  kernels::LensPhi<Table> lens;
  for (int p = 0; p < 4; ++p) lens.table[p] = lens_table_[p].view();
  for (int s = 0; s < 2; ++s) {
    lens.radius[s] = phi_radius_[s];
    lens.half_d[s] = 0.5 * diameter_[s];
  }
  for (int p = 0; p < 4; ++p) lens.range2[p] = pair_phi2_[p];
  return lens;
}

template <class Config>
Simulation::GrainFinish<Config::with_phi, Config::wall, Config::friction> Simulation::grain_finish() {
  return GrainFinish<Config::with_phi, Config::wall, Config::friction>{
      *this,      state_.y.data(), state_.species.data(), fy_.data(), phi_.data(), fx_.data(),
      torque_.data(), history_.walls()};
}

// Calls fn(PairConfig<...>{}) for the pair laws this model runs.
template <class Fn>
void Simulation::with_pair_config(Fn&& fn) {
  const bool empty = model_.phi_wall == PhiWall::Empty;
  if (frictional_) {
    if (!phi_in_pass()) return fn(PairConfig<false, PhiWall::Empty, false, true>{});
    if (use_lens_table_) {
      if (empty) fn(PairConfig<true, PhiWall::Empty, true, true>{});
      else fn(PairConfig<true, PhiWall::Exclude, true, true>{});
    } else {
      if (empty) fn(PairConfig<true, PhiWall::Empty, false, true>{});
      else fn(PairConfig<true, PhiWall::Exclude, false, true>{});
    }
    return;
  }
  if (!phi_in_pass()) return fn(PairConfig<false, PhiWall::Empty, false>{});
  if (use_lens_table_) {
    if (empty) fn(PairConfig<true, PhiWall::Empty, true>{});
    else fn(PairConfig<true, PhiWall::Exclude, true>{});
  } else {
    if (empty) fn(PairConfig<true, PhiWall::Empty, false>{});
    else fn(PairConfig<true, PhiWall::Exclude, false>{});
  }
}

// Calls fn(pass) with the force pass of Config: the normal contact, the lens areas of φ when φ is
// needed every step, and the per-grain operators. New pair laws join the law list here.
template <class Config, class Sink, class Fn>
void Simulation::with_force_pass(Sink sink, std::size_t defer_end, Fn&& fn) {
  const auto finish = grain_finish<Config>();
  if constexpr (Config::with_phi) {
    const auto lens = lens_phi<Config::table>();
    if constexpr (Config::friction) {
      const kernels::TangentialContact tangential = tangential_contact();
      ForcePass pass(sink, finish, defer_end, contact_, lens, tangential);
      fn(pass);
    } else {
      ForcePass pass(sink, finish, defer_end, contact_, lens);
      fn(pass);
    }
  } else {
    if constexpr (Config::friction) {
      const kernels::TangentialContact tangential = tangential_contact();
      ForcePass pass(sink, finish, defer_end, contact_, tangential);
      fn(pass);
    } else {
      ForcePass pass(sink, finish, defer_end, contact_);
      fn(pass);
    }
  }
}

}  // namespace shields
