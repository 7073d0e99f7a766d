#pragma once
// Minimum image in x for two positions that both lie in [0, W] (the engine keeps x in [0, W)).
namespace shields {

// Equal, bit for bit, to dx - W * nearbyint(dx * inv_w) whenever |dx * inv_w| < 1.5 (nearbyint
// rounds the tie 0.5 to 0, as here), but branch-free selects instead of a libm call: the compiler
// can inline and vectorise it (std::nearbyint is a call without SSE4.1).
inline double min_image(double dx, double W, double inv_w) {
  const double q = dx * inv_w;
  return dx - (q > 0.5 ? W : (q < -0.5 ? -W : 0.0));
}

// The other image of a pair whose minimum image is d_min (|d_min| <= W/2): the one across the
// period, which a bed narrower than twice the cutoff can also bring within reach.
inline double other_image(double d_min, double W) { return d_min > 0 ? d_min - W : d_min + W; }

}  // namespace shields
