#pragma once
// The back ends of a Simulation (docs/model.md, "Where a back end plugs in"): how a step's passes
// are executed over the bed, apart from what they compute (the force field, the laws and the
// integrator's per-grain passes, engine/force_field.hpp, engine/pair_loop.hpp,
// engine/integrator.cpp). Every back end has the interface of the concept `Backend`, over the
// step's data (StepData, engine/step_data.hpp: all a back end may touch; no back end is a friend
// of the Simulation):
//   int threads() const;                                threads it runs on
//   void step(StepData&, double dt);                    one whole step (Simulation::step delegates)
//   void forces(StepData&);                             forces, torques, φ at the current positions
//   bool first_half(StepData&, double dt);              O(dt/2) B(dt/2) A(dt); true: rebuild the list
//   void forces_and_second_half(StepData&, double dt);  forces, then u_i, B(dt/2), O(dt/2) and
//                                                       the observables
//   void measure(StepData&);                            the observables of the current state
//   void rebuild_list(StepData&, bool sort);            the lists at the current positions (with
//                                                       sort, the grains re-sorted by cell first),
//                                                       the springs kept through their keyed form
//   void advance_phi(StepData&, double dt);             the lazy φ after a drift (phi_tolerance)
//   const std::vector<double>& phi(StepData&);          the exact φ_i now (φ on demand)
//   double potential_energy(const StepData&) const;     the laws' energies (and the springs' alone:
//   double tangential_energy(const StepData&) const;    tangential_energy)
//   std::vector<GrainMoment> grain_moments(const StepData&) const;
//   std::vector<KeyedContact> keyed_springs(const StepData&) const;   the springs by grain ids
//   void take_springs(StepData&, const std::vector<KeyedContact>&);   and laid out on its rows
//   void sync(StepData&) const;                         before a host read of the bed: its host
//                                                       copy (the StepData's arrays) made current
// The Simulation holds one as a std::variant (a new back end is one class and one alternative
// there) and chooses it by its thread count (Simulation::set_threads).
#include <array>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "shields/engine/contact_history.hpp"
#include "shields/engine/pair_loop.hpp"

namespace shields {

struct StepData;

// Per-grain force-moment tensor M^i = (1/r_i) Σ_j F^ij ⊗ r^ij (r_i grain radius, r^ij branch
// vector to the contact point), components xx, xy, yx, yy.
using GrainMoment = std::array<double, 4>;

// The observables' partial sums over a block of grains.
struct BlockSums {
  double a2max = 0, v2max = 0, sum_vx = 0, ke = 0, rke = 0;
  std::int64_t contacts = 0;
  char pad[16];  // keep two threads' partials off one cache line
};

template <class B>
concept Backend = requires(B b, const B& cb, StepData& sim, const StepData& csim, double dt,
                           bool sort, const std::vector<KeyedContact>& keyed) {
  { cb.threads() } -> std::same_as<int>;
  b.step(sim, dt);
  b.forces(sim);
  { b.first_half(sim, dt) } -> std::same_as<bool>;
  b.forces_and_second_half(sim, dt);
  b.measure(sim);
  b.rebuild_list(sim, sort);
  b.advance_phi(sim, dt);
  { b.phi(sim) } -> std::same_as<const std::vector<double>&>;
  { cb.potential_energy(csim) } -> std::same_as<double>;
  { cb.tangential_energy(csim) } -> std::same_as<double>;
  { cb.grain_moments(csim) } -> std::same_as<std::vector<GrainMoment>>;
  { cb.keyed_springs(csim) } -> std::same_as<std::vector<KeyedContact>>;
  b.take_springs(sim, keyed);
  cb.sync(sim);
};

// What the host back ends share (engine/backend.cpp): the whole step from the back end's own
// passes (Self's first_half and forces_and_second_half), and the host code over the StepData's
// arrays (engine/host_passes.cpp) for the rest, over the rows Self's passes run on (pair_rows:
// the neighbour list here, every pair on the reference back end), on which the springs are laid
// out. sync does nothing: the host back ends work on the StepData's arrays themselves.
template <class Self>
class HostBackend {
 public:
  void step(StepData& sim, double dt);
  void rebuild_list(StepData& sim, bool sort);
  void advance_phi(StepData& sim, double dt);
  const std::vector<double>& phi(StepData& sim);
  double potential_energy(const StepData& sim) const;
  double tangential_energy(const StepData& sim) const;
  std::vector<GrainMoment> grain_moments(const StepData& sim) const;
  std::vector<KeyedContact> keyed_springs(const StepData& sim) const;
  void take_springs(StepData& sim, const std::vector<KeyedContact>& keyed);
  void sync(StepData&) const {}
  // The grains over the rows of the passes, and the rows the springs are laid out on: the
  // neighbour list.
  PairSource pair_rows(const StepData& sim) const;
  SlotRows spring_rows(const StepData& sim) const;

 protected:
  Self& self() { return static_cast<Self&>(*this); }
  const Self& self() const { return static_cast<const Self&>(*this); }
};

// One thread: the integrator's passes over [0, n) around Self::forces, the force pass over its
// rows (the serial and the reference back ends).
template <class Self>
class OneThread : public HostBackend<Self> {
 public:
  int threads() const { return 1; }
  bool first_half(StepData& sim, double dt);
  // Self's force pass, the custom force, the lazy φ, the second half and the observables.
  void forces_and_second_half(StepData& sim, double dt);
  void measure(StepData& sim);
};

// One thread over the neighbour list (engine/backend.cpp).
class SerialBackend : public OneThread<SerialBackend> {
 public:
  void forces(StepData& sim);
};

// Deterministic OpenMP (engine/backend_threaded.cpp, docs/performance.md "OpenMP threads"): the
// grains, in list order, cut into `threads` contiguous blocks of equal work; each block's rows of
// the half list write to its own grains and, through a spill buffer, to later blocks' grains,
// added in block order after a barrier. The sums' order depends on n, the list and the thread
// count only: bitwise reproducible for a given count.
class ThreadedBackend : public HostBackend<ThreadedBackend> {
 public:
  explicit ThreadedBackend(int threads) : threads_(threads) {}
  int threads() const { return threads_; }
  void forces(StepData& sim);
  bool first_half(StepData& sim, double dt);
  void forces_and_second_half(StepData& sim, double dt);
  void measure(StepData& sim);

 private:
  void update_partition(const StepData& sim);
  template <class Config>
  std::int64_t finalize_rows(StepData& sim, std::size_t i0, std::size_t i1, std::size_t b);
  template <class Config>
  void threaded_forces(StepData& sim, bool then_second_half, double dt);
  void dispatch(StepData& sim, bool then_second_half, double dt);

  int threads_ = 2;
  std::vector<std::size_t> block_;      // threads_ + 1 block bounds
  std::vector<std::size_t> reach_;      // per block: 1 + the largest j its rows write (>= block end)
  std::vector<std::size_t> defer_end_;  // per block: rows below it get earlier blocks' spill
  std::vector<std::size_t> spill_off_;  // per block: offset of its spill in spill_*_
  std::vector<double> spill_fx_, spill_fy_, spill_phi_, spill_tq_;
  std::vector<BlockSums> partial_;
  std::int64_t partition_builds_ = -1;  // the list's builds() the partition was made for
};

// The test oracle (engine/backend_reference.cpp): the serial back end with the neighbour list
// replaced by every pair, each image in reach of a narrow bed; the laws decide which pairs
// interact. A listed pair's terms are added in the same order as the list's rows hold them
// (ascending j, then the image), so its forces are the serial back end's bit for bit when the
// list misses nothing. Its rows carry the energies, the moments and the contact springs too (laid
// out on them through their keyed form: on choosing it, and at every re-sort of the grains). The
// integrator's passes, the observables, the sort and the lists (the displacement test) are the
// serial back end's.
class ReferenceBackend : public OneThread<ReferenceBackend> {
 public:
  explicit ReferenceBackend(const StepData& sim);  // the rows of this bed (n and width)
  void forces(StepData& sim);
  PairSource pair_rows(const StepData& sim) const;  // the grains over every pair
  SlotRows spring_rows(const StepData&) const { return SlotRows(start_, neighbors_); }

 private:
  std::vector<std::uint32_t> start_, neighbors_;  // every pair j > i of each row
  std::vector<std::uint8_t> images_;              // with both images: 0 the minimum, 1 the other
};

static_assert(Backend<SerialBackend> && Backend<ThreadedBackend> && Backend<ReferenceBackend>);

}  // namespace shields
