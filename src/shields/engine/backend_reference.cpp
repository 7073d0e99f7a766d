// The reference back end (engine/backend.hpp): the serial back end's passes with every pair in
// place of the neighbour list, a test oracle for the list, its cells and the back ends' plumbing.
#include "shields/engine/backend.hpp"
#include "shields/engine/simulation.hpp"

namespace shields {

void ReferenceBackend::forces(StepData& sim) {
  const State& s = sim.bed_.state;
  const auto n = static_cast<std::uint32_t>(s.size());
  // A bed narrower than twice the largest cutoff can bring a pair's other image in reach too
  // (the neighbour list's rule, engine/neighbors.hpp): both images, minimum first.
  const bool narrow = s.width < 2.0 * sim.ff_.range.cell_size;
  // The rows depend on n and the images only: made once per bed.
  if (start_.size() != std::size_t{n} + 1 || narrow != narrow_) {
    narrow_ = narrow;
    start_.assign(n + 1, 0);
    neighbors_.clear();
    images_.clear();
    for (std::uint32_t i = 0; i < n; ++i) {
      start_[i] = static_cast<std::uint32_t>(neighbors_.size());
      for (std::uint32_t j = i + 1; j < n; ++j)
        for (std::uint8_t image = 0; image <= (narrow ? 1 : 0); ++image) {
          neighbors_.push_back(j);
          if (narrow) images_.push_back(image);
        }
    }
    start_[n] = static_cast<std::uint32_t>(neighbors_.size());
  }
  sim.forces_over(PairSource{s.x.data(), s.y.data(), s.species.data(), start_.data(),
                             neighbors_.data(), s.width, 1.0 / s.width,
                             narrow ? images_.data() : nullptr});
}

void ReferenceBackend::forces_and_second_half(StepData& sim, double dt) {
  sim.phi_current_ = false;
  forces(sim);
  serial_after_forces(sim, dt);
}

}  // namespace shields
