// The eddies of the turbulent velocity fluctuations (engine/eddies.hpp).
#include "shields/engine/eddies.hpp"

#include <utility>

#include "shields/kernels/philox.hpp"

namespace shields {

namespace {

// The key: the run's seed, its high word tagged by the stream ('eddy' for the normals, 'phas'
// for the first eddies' ends), so the two streams and the placement's generator never share
// numbers.
constexpr std::uint32_t stream_normals = 0x65646479u, stream_phase = 0x70686173u;

kernels::Philox4x32Key key_of(std::uint64_t seed, std::uint32_t stream) {
  return {static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32) ^ stream};
}

kernels::Philox4x32Counter counter_of(std::int64_t id, std::int64_t k) {
  const auto uid = static_cast<std::uint64_t>(id), uk = static_cast<std::uint64_t>(k);
  return {static_cast<std::uint32_t>(uk), static_cast<std::uint32_t>(uk >> 32),
          static_cast<std::uint32_t>(uid), static_cast<std::uint32_t>(uid >> 32)};
}

}  // namespace

void Eddies::normals(std::uint64_t seed, std::int64_t id, std::int64_t k, double& xi_x,
                     double& xi_y) {
  const auto xi = kernels::normal_pair(
      kernels::philox4x32_10(counter_of(id, k), key_of(seed, stream_normals)));
  xi_x = xi[0];
  xi_y = xi[1];
}

double Eddies::first_phase(std::uint64_t seed, std::int64_t id) {
  const auto r = kernels::philox4x32_10(counter_of(id, 0), key_of(seed, stream_phase));
  return kernels::uniform53(r[0], r[1]);
}

void Eddies::permute(const std::vector<std::uint32_t>& order) {
  const std::size_t n = order.size();
  if (index_.size() != n) return;  // not started yet (the constructor's first sort)
  std::vector<std::int64_t> index(n);
  std::vector<double> end(n), xi_x(n), xi_y(n);
  for (std::size_t k = 0; k < n; ++k) {
    index[k] = index_[order[k]];
    end[k] = end_[order[k]];
    xi_x[k] = xi_x_[order[k]];
    xi_y[k] = xi_y_[order[k]];
  }
  index_ = std::move(index);
  end_ = std::move(end);
  xi_x_ = std::move(xi_x);
  xi_y_ = std::move(xi_y);
}

void Eddies::restore(const std::vector<std::int64_t>& ids, std::vector<std::int64_t> index,
                     std::vector<double> end) {
  index_ = std::move(index);
  end_ = std::move(end);
  xi_x_.resize(ids.size());
  xi_y_.resize(ids.size());
  for (std::size_t i = 0; i < ids.size(); ++i) draw(i, ids[i]);
}

}  // namespace shields
