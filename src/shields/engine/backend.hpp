#pragma once
// The back ends of a Simulation (docs/model.md, "Where a back end plugs in"): how a step's passes
// are executed over the bed, apart from what they compute (the force field, the laws and the
// integrator's per-grain passes, engine/force_field.hpp, engine/pair_loop.hpp,
// engine/integrator.cpp). Every back end has the interface of the concept `Backend`, over the
// step's data (StepData, engine/step_data.hpp: all a back end may touch; no back end is a friend
// of the Simulation):
//   int threads() const;                                threads it runs on
//   void forces(StepData&);                             forces, torques, φ at the current positions
//   bool first_half(StepData&, double dt);              O(dt/2) B(dt/2) A(dt); true: rebuild the list
//   void forces_and_second_half(StepData&, double dt);  forces, then u_i, B(dt/2), O(dt/2) and
//                                                       the observables
//   void measure(StepData&);                            the observables of the current state
// The Simulation holds one as a std::variant (a new back end is one class and one alternative
// there) and chooses it by its thread count (Simulation::set_threads).
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace shields {

struct StepData;

// The observables' partial sums over a block of grains.
struct BlockSums {
  double a2max = 0, v2max = 0, sum_vx = 0, ke = 0, rke = 0;
  std::int64_t contacts = 0;
  char pad[16];  // keep two threads' partials off one cache line
};

template <class B>
concept Backend = requires(B b, const B& cb, StepData& sim, double dt) {
  { cb.threads() } -> std::same_as<int>;
  b.forces(sim);
  { b.first_half(sim, dt) } -> std::same_as<bool>;
  b.forces_and_second_half(sim, dt);
  b.measure(sim);
};

// One thread, after the force pass of a step: the custom force, the lazy φ, the second half over
// [0, n) and the observables (the serial and the reference back ends).
void serial_after_forces(StepData& sim, double dt);

// One thread: every pass over [0, n) (engine/simulation.cpp).
class SerialBackend {
 public:
  int threads() const { return 1; }
  void forces(StepData& sim);
  bool first_half(StepData& sim, double dt);
  void forces_and_second_half(StepData& sim, double dt);
  void measure(StepData& sim);
};

// Deterministic OpenMP (engine/backend_threaded.cpp, docs/performance.md "OpenMP threads"): the
// grains, in list order, cut into `threads` contiguous blocks of equal work; each block's rows of
// the half list write to its own grains and, through a spill buffer, to later blocks' grains,
// added in block order after a barrier. The sums' order depends on n, the list and the thread
// count only: bitwise reproducible for a given count.
class ThreadedBackend {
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
// replaced by every pair, each image in reach of a narrow bed, rebuilt at every force pass; the
// laws decide which pairs interact. A listed pair's terms are added in the same order as the
// list's rows hold them (ascending j, then the image), so its forces are the serial back end's
// bit for bit when the list misses nothing. Without contact springs (model.friction = 0 and no
// Coulomb wall): those are kept per entry of the neighbour list. The integrator's passes and the
// observables are the serial back end's.
class ReferenceBackend : public SerialBackend {
 public:
  void forces(StepData& sim);
  void forces_and_second_half(StepData& sim, double dt);

 private:
  std::vector<std::uint32_t> start_, neighbors_;  // every pair j > i of each row
  std::vector<std::uint8_t> images_;              // with both images: 0 the minimum, 1 the other
  bool narrow_ = false;
};

static_assert(Backend<SerialBackend> && Backend<ThreadedBackend> && Backend<ReferenceBackend>);

}  // namespace shields
