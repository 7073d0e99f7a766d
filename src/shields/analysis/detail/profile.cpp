#include "shields/analysis/detail/profile.hpp"

#include <cmath>

namespace shields::analysis::detail {

double golden_maximum(const Scalar& f, double a, double b, double tolerance) {
  const double r = (std::sqrt(5.0) - 1.0) / 2.0;
  double c = b - r * (b - a), d = a + r * (b - a);
  double fc = f(c), fd = f(d);
  for (int i = 0; i < 200 && std::abs(b - a) > tolerance * (1.0 + std::abs(a) + std::abs(b)); ++i) {
    if (fc >= fd) {
      b = d, d = c, fd = fc;
      c = b - r * (b - a), fc = f(c);
    } else {
      a = c, c = d, fc = fd;
      d = a + r * (b - a), fd = f(d);
    }
  }
  return fc >= fd ? c : d;
}

double profile_bound(const Scalar& f, double t0, double level, double step, double limit,
                     bool& open) {
  open = false;
  const double dir = step > 0 ? 1.0 : -1.0;
  double inside = t0;
  for (;;) {
    double next = inside + step;
    if (dir * (next - limit) >= 0.0) next = limit;
    if (!(f(next) >= level)) {
      double out = next;
      for (int i = 0; i < 45; ++i) {
        const double mid = 0.5 * (inside + out);
        (f(mid) >= level ? inside : out) = mid;
      }
      return 0.5 * (inside + out);
    }
    inside = next;
    if (inside == limit) {
      open = true;
      return limit;
    }
  }
}

}  // namespace shields::analysis::detail
