// The reference back end (engine/backend.hpp): the serial back end's passes with every pair in
// place of the neighbour list, a test oracle for the list, its cells and the back ends' plumbing.
#include "shields/engine/backend.hpp"
#include "shields/engine/step_data.hpp"

namespace shields {

// The rows depend on n and the images only: made once per bed. A bed narrower than twice the
// largest cutoff can bring a pair's other image in reach too (the neighbour list's rule,
// engine/neighbors.hpp): both images, minimum first.
ReferenceBackend::ReferenceBackend(const StepData& sim) {
  const State& s = sim.bed_.state;
  const auto n = static_cast<std::uint32_t>(s.size());
  const bool narrow = s.width < 2.0 * sim.ff_.range.cell_size;
  start_.assign(n + 1, 0);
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

PairSource ReferenceBackend::pair_rows(const StepData& sim) const {
  const State& s = sim.bed_.state;
  return PairSource{s.x.data(),     s.y.data(),         s.species.data(),
                    start_.data(),  neighbors_.data(),  s.width,
                    1.0 / s.width,  images_.empty() ? nullptr : images_.data()};
}

void ReferenceBackend::forces(StepData& sim) { force_pass_over(sim, pair_rows(sim)); }

}  // namespace shields
