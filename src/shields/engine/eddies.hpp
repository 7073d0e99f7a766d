#pragma once
// The eddies of the turbulent velocity fluctuations (turbulence.fluctuations = "random_walk",
// docs/model.md "Turbulent fluctuations"): a discrete random walk per grain. Grain i sees the
// fluctuation u'_i = σ_i (ξx_i, ξy_i) added to the fluid velocity it is dragged toward, with
// (ξx, ξy) two standard normal numbers held for one eddy lifetime and then drawn anew. σ_i is the
// engine's (it follows the flow at every step); this class keeps the eddies: for each grain its
// eddy index k_i, the time its eddy ends and its (ξx, ξy), a function of (seed, grain id, k_i)
// alone (kernels/philox.hpp), so a run is the same bit for bit on any thread count and after a
// restart, and replicas of other seeds are independent.
//
// Lifetimes: each eddy lasts the lifetime the engine gives when it is drawn (τ_e, fixed for the
// prescribed fluid profiles; ℓ_m/σ at the grain for the coupled fluid). An eddy is renewed at the
// first step that starts at or after its end, and the next one ends a lifetime after that end, so
// the eddies of a fixed lifetime tile time exactly. The first eddy of a grain ends after a
// uniformly drawn fraction of its lifetime: the stationary state of the renewal process, in which
// the fluctuation's autocorrelation is 1 − |t|/τ_e for |t| < τ_e and 0 beyond.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace shields {

class Eddies {
 public:
  Eddies() = default;
  explicit Eddies(std::uint64_t seed) : seed_(seed) {}

  // The first eddy of every grain at time t0 (ids in the engine's order); lifetime(i) the
  // lifetime of grain i's eddy drawn now.
  template <class Lifetime>
  void start(const std::vector<std::int64_t>& ids, double t0, Lifetime&& lifetime) {
    const std::size_t n = ids.size();
    index_.assign(n, 0);
    end_.resize(n);
    xi_x_.resize(n);
    xi_y_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      draw(i, ids[i]);
      end_[i] = t0 + (1.0 - phase(ids[i])) * lifetime(i);
    }
  }
  // The eddies that have ended by time t are renewed (a lifetime shorter than the step renews
  // once a step), each then announced to renewed(i).
  template <class Lifetime, class Renewed>
  void renew(const std::vector<std::int64_t>& ids, double t, Lifetime&& lifetime,
             Renewed&& renewed) {
    for (std::size_t i = 0; i < ids.size(); ++i) {
      if (end_[i] > t) continue;
      ++index_[i];
      draw(i, ids[i]);
      const double life = lifetime(i), next = end_[i] + life;
      end_[i] = next > t ? next : t + life;
      renewed(i);
    }
  }
  template <class Lifetime>
  void renew(const std::vector<std::int64_t>& ids, double t, Lifetime&& lifetime) {
    renew(ids, t, lifetime, [](std::size_t) {});
  }
  // The grains were reordered: grain k now is grain order[k] before.
  void permute(const std::vector<std::uint32_t>& order);
  // The eddies of a checkpoint (engine's order), their (ξx, ξy) drawn again from (seed, id, k).
  void restore(const std::vector<std::int64_t>& ids, std::vector<std::int64_t> index,
               std::vector<double> end);

  const std::vector<std::int64_t>& index() const { return index_; }
  const std::vector<double>& end() const { return end_; }
  const double* xi_x() const { return xi_x_.data(); }
  const double* xi_y() const { return xi_y_.data(); }

  // (ξx, ξy) of eddy k of grain `id`, and the uniform fraction in [0, 1) that places the first
  // eddy's end: the generator's two streams.
  static void normals(std::uint64_t seed, std::int64_t id, std::int64_t k, double& xi_x,
                      double& xi_y);
  static double first_phase(std::uint64_t seed, std::int64_t id);

 private:
  void draw(std::size_t i, std::int64_t id) { normals(seed_, id, index_[i], xi_x_[i], xi_y_[i]); }
  double phase(std::int64_t id) const { return first_phase(seed_, id); }

  std::uint64_t seed_ = 0;
  std::vector<std::int64_t> index_;
  std::vector<double> end_, xi_x_, xi_y_;
};

}  // namespace shields
