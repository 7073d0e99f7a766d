#pragma once
// The engine's passes, shared by the serial step (simulation.cpp) and the threaded policy
// (backend_threaded.cpp): which pair laws a model runs (with_pair_config: a type list composed
// from the model, one slot per law), the force pass of a configuration (with_force_pass), and the
// per-grain operators that end a row (GrainFinish for forces and φ, GrainTerms for the energy and
// force moments of the wall and gravity). Internal to engine/.
#include <cstdint>
#include <type_traits>
#include <variant>

#include "shields/engine/simulation.hpp"
#include "shields/kernels/pair_laws.hpp"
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

// A choice for one slot of the pair-law list: law T (void: none), and for the φ slot the wall rule
// of the φ normalisation.
template <class T, PhiWall W = PhiWall::Empty>
struct LawSlot {
  using type = T;
  static constexpr PhiWall wall = W;
};
template <class T>
inline constexpr bool is_lens = false;
template <bool Table>
inline constexpr bool is_lens<kernels::LensPhi<Table>> = true;

// Calls fn(Simulation::PairConfig<W, Chosen..., one type per slot>{}) for the alternative each
// slot (a std::variant of LawSlot) holds.
template <template <PhiWall, class...> class Config, PhiWall W, class... Chosen, class Fn>
void compose(kernels::TypeList<Chosen...>, Fn& fn) {
  fn(Config<W, Chosen...>{});
}
template <template <PhiWall, class...> class Config, PhiWall W, class... Chosen, class Fn,
          class Slot, class... Slots>
void compose(kernels::TypeList<Chosen...>, Fn& fn, const Slot& slot, const Slots&... rest) {
  std::visit(
      [&](auto choice) {
        using C = decltype(choice);
        using T = typename C::type;
        if constexpr (std::is_void_v<T>)
          compose<Config, W>(kernels::TypeList<Chosen...>{}, fn, rest...);
        else
          compose<Config, is_lens<T> ? C::wall : W>(kernels::TypeList<Chosen..., T>{}, fn, rest...);
      },
      slot);
}

// The slot of an optional law of the model (kernels/pair_laws.hpp): on where the model has it.
template <class L>
std::variant<LawSlot<void>, LawSlot<L>> optional_slot(const std::optional<L>& law) {
  if (law) return LawSlot<L>{};
  return LawSlot<void>{};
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
    const double yi = y[i], d = sim.ff_.diameter[s];
    int contacts = 0;
    if (kernels::touches_wall(d, yi)) {
      fy[i] += kernels::wall_force(sim.ff_.contact.K, d, yi);
      contacts = 1;
    }
    if constexpr (Friction) {
      if (sim.ff_.wall_coulomb) {
        kernels::TangentialHistory& h = wall_history[i];
        if (!kernels::touches_wall(d, yi)) {
          h = {};
        } else {
          const double f = kernels::wall_tangential(
              sim.ff_.wall_law[s], sim.ff_.contact.K, d, yi, sim.bed_.state.vx[i], sim.bed_.state.vy[i],
              sim.bed_.state.omega[i], h, sim.history_dt_);
          fx[i] -= f;
          tq[i] -= yi * f;
        }
      }
    }
    fy[i] -= sim.ff_.mass[s] * sim.gravity_;
    if constexpr (WithPhi) phi[i] = sim.ff_.normalised_phi(Wall, phi[i], s, yi);
    return contacts;
  }
};

// The per-grain parts of the laws in the energy and force-moment passes: the normal contact's
// wall and gravity, and the Coulomb wall's spring with the tangential law.
template <bool Friction>
struct Simulation::GrainTerms {
  const Simulation& sim;
  template <class L>
  void add_energy(std::size_t i, double& u) const {
    const int s = sim.bed_.state.species[i];
    const double y = sim.bed_.state.y[i];
    if constexpr (std::is_same_v<L, kernels::HarmonicContact>) {
      u += kernels::wall_energy(sim.ff_.contact.K, sim.ff_.diameter[s], y);
      u += sim.ff_.mass[s] * sim.gravity_ * y;
    } else if constexpr (std::is_same_v<L, kernels::TangentialContact>) {
      u += kernels::tangential_energy(sim.ff_.wall_law[s], sim.bed_.history.walls()[i].spring);
    }
  }
  // The wall: the contact point is y = 0 (midway to the mirror image), straight below the centre;
  // the Coulomb wall's tangential force (-F_t, 0) acts there too.
  void add_moment(std::size_t i, GrainMoment& m) const {
    const double d = sim.ff_.diameter[sim.bed_.state.species[i]], y = sim.bed_.state.y[i];
    const double fw = kernels::wall_force(sim.ff_.contact.K, d, y);
    if (fw > 0) m[3] += (2.0 / d) * fw * (-y);
    if constexpr (Friction)
      if (sim.ff_.wall_coulomb && fw > 0) m[1] += (2.0 / d) * sim.bed_.history.walls()[i].force * y;
  }
};

template <class Config>
Simulation::GrainFinish<Config::with_phi, Config::wall, Config::friction> Simulation::grain_finish() {
  return GrainFinish<Config::with_phi, Config::wall, Config::friction>{
      *this,      bed_.state.y.data(), bed_.state.species.data(), bed_.fy.data(), bed_.phi.data(), bed_.fx.data(),
      bed_.torque.data(), bed_.history.walls()};
}

// The laws of a configuration, made for this pass (their views point into *this, which may move).
template <class... L>
std::tuple<L...> Simulation::laws_of(kernels::TypeList<L...>) const {
  return {law_of(std::type_identity<L>{})...};
}

// Calls fn(PairConfig<...>{}) with the pair laws this model runs, a type list composed slot by
// slot: the normal contact; the lens areas of φ where the pass sums φ (tables or the closed form,
// and the wall rule of its normalisation); the tangential law with friction; each optional law of
// the model (kernels/pair_laws.hpp). with_phi = false leaves the φ slot empty (the energy and
// moment passes, which φ does not enter).
template <class Fn>
void Simulation::with_pair_config(Fn&& fn, bool with_phi) const {
  using engine_detail::LawSlot;
  using kernels::LensPhi;
  std::variant<LawSlot<void>, LawSlot<LensPhi<true>, PhiWall::Empty>,
               LawSlot<LensPhi<true>, PhiWall::Exclude>, LawSlot<LensPhi<false>, PhiWall::Empty>,
               LawSlot<LensPhi<false>, PhiWall::Exclude>>
      phi;
  if (with_phi && ff_.phi_in_pass()) {
    const bool empty = model_.phi_wall == PhiWall::Empty;
    if (ff_.use_lens_table) {
      if (empty) phi.emplace<1>();
      else phi.emplace<2>();
    } else {
      if (empty) phi.emplace<3>();
      else phi.emplace<4>();
    }
  }
  std::variant<LawSlot<void>, LawSlot<kernels::TangentialContact>> tangential;
  if (ff_.frictional) tangential.emplace<1>();
  std::apply(
      [&](const auto&... optional) {
        engine_detail::compose<PairConfig, PhiWall::Empty>(
            kernels::TypeList<kernels::HarmonicContact>{}, fn, phi, tangential,
            engine_detail::optional_slot(optional)...);
      },
      model_.pair_laws);
}

// Calls fn(pass) with the force pass of Config: its pair laws and the per-grain operators.
template <class Config, class Sink, class Fn>
void Simulation::with_force_pass(Sink sink, std::size_t defer_end, Fn&& fn) {
  const auto finish = grain_finish<Config>();
  auto laws = laws_of(typename Config::laws{});
  // The force pass of a step advances the tangential springs (kAdvance): writable here alone.
  if constexpr (Config::friction)
    std::get<kernels::TangentialContact>(laws).advance = bed_.history.pairs();
  ForcePass pass(sink, finish, defer_end, std::move(laws));
  fn(pass);
}

}  // namespace shields
