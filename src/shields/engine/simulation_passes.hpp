#pragma once
// The engine's passes (members of the step's data, StepData: engine/step_data.hpp), shared by
// the host passes (host_passes.cpp: the serial force pass, energies, moments) and the threaded
// back end (backend_threaded.cpp): which laws a model runs (with_law_config: a type list of pair
// and grain laws composed from the model, one slot per law), the law objects a pass runs
// (laws_of, and advancing_laws_of for the force pass of a step), the force pass of a
// configuration (with_force_pass, with the grain operator that ends a row, grain_finish) and its
// energy and moment passes. Nothing here tests a law's type: the passes (engine/pair_loop.hpp)
// read what each law provides. Internal to engine/.
#include <cstdint>
#include <type_traits>
#include <variant>

#include "shields/engine/step_data.hpp"
#include "shields/kernels/gravity.hpp"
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

// A choice for one slot of the law list: law T (void: none), and for the φ slot the wall rule of
// the φ normalisation (taken by the law that provides kPhi).
template <class T, PhiWall W = PhiWall::Empty>
struct LawSlot {
  using type = T;
  static constexpr PhiWall wall = W;
};

// Calls fn(StepData::LawConfig<W, Chosen..., one type per slot>{}) for the alternative each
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
          compose<Config, (T::provides & kernels::kPhi) != 0 ? C::wall : W>(
              kernels::TypeList<Chosen..., T>{}, fn, rest...);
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

// φ_i from grain i's lens sum in the force pass (ForceField::normalised_phi, wall rule W).
template <PhiWall W>
struct StepData::PhiOf {
  static constexpr bool on = true;
  const ForceField* ff;
  double operator()(double lens_sum, int s, double y) const {
    return ff->normalised_phi(W, lens_sum, s, y);
  }
};

template <class Config>
auto StepData::grain_finish() {
  using Phi = std::conditional_t<Config::with_phi, PhiOf<Config::wall>, NoPhi>;
  auto laws = advancing_laws_of(GrainLawsOf<typename Config::laws>{});
  Phi phi{};
  if constexpr (Config::with_phi) phi.ff = &ff_;
  return std::apply(
      [&](auto&... law) {
        return GrainFinish<Phi, std::decay_t<decltype(law)>...>{
            std::move(laws), phi, bed_.state.y.data(), bed_.state.species.data(),
            GrainArrays{bed_.fx.data(), bed_.fy.data(), bed_.phi.data(),
                        Config::rotation ? bed_.torque.data() : nullptr}};
      },
      laws);
}

// The laws of a configuration, made for this pass (their views point into *this, which may move);
// for the force pass of a step, with the stores of the laws with history writable (advancing).
template <class... L>
std::tuple<L...> StepData::laws_of(kernels::TypeList<L...>) const {
  return {law_of(std::type_identity<L>{})...};
}
template <class... L>
std::tuple<L...> StepData::advancing_laws_of(kernels::TypeList<L...> list) {
  std::tuple<L...> laws = laws_of(list);
  std::apply([this](auto&... law) { (make_advancing(law), ...); }, laws);
  return laws;
}

// Calls fn(LawConfig<...>{}) with the laws this model runs, a type list composed slot by slot:
// the normal contact, the wall and gravity; the lens areas of φ where the pass sums φ (tables or
// the closed form, and the wall rule of its normalisation); the tangential law with friction, and
// the Coulomb wall with it where model.wall_friction = "coulomb"; each optional law of the model
// (kernels/pair_laws.hpp). with_phi = false leaves the φ slot empty (the energy and moment passes,
// which φ does not enter).
template <class Fn>
void StepData::with_law_config(Fn&& fn, bool with_phi) const {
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
  std::variant<LawSlot<void>, LawSlot<kernels::CoulombWall>> coulomb;
  if (ff_.frictional && ff_.wall_coulomb) coulomb.emplace<1>();
  std::apply(
      [&](const auto&... optional) {
        engine_detail::compose<LawConfig, PhiWall::Empty>(
            kernels::TypeList<kernels::HarmonicContact, kernels::WallContact, kernels::Gravity>{},
            fn, phi, tangential, coulomb, engine_detail::optional_slot(optional)...);
      },
      model_.pair_laws);
}

// Calls fn(pass) with the force pass of Config: its pair laws and the grain operator. The force
// pass of a step advances the springs (kAdvance): their stores are writable here alone.
template <class Config, class Sink, class Fn>
void StepData::with_force_pass(Sink sink, std::size_t defer_end, Fn&& fn) {
  const auto finish = grain_finish<Config>();
  ForcePass pass(sink, finish, defer_end, advancing_laws_of(PairLawsOf<typename Config::laws>{}));
  fn(pass);
}

// The energy and force-moment passes of Config over the bed.
template <class Config>
auto StepData::energy_pass() const {
  return EnergyPass{laws_of(typename Config::laws{}), bed_.state.y.data(),
                    bed_.state.species.data()};
}
template <class Config>
auto StepData::moment_pass(GrainMoment* m) const {
  return MomentPass{laws_of(typename Config::laws{}), ff_.diameter, m, bed_.state.y.data(),
                    bed_.state.species.data()};
}

}  // namespace shields
