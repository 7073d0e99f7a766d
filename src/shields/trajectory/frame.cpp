#include "shields/trajectory/frame.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "shields/base/error.hpp"

namespace shields::trajectory {

namespace {

void check_length(const char* context, const char* name, std::size_t size, std::size_t n) {
  if (size != n) {
    throw Error(
        fmt::format("{}: frame has {} grains but {} entries in '{}'", context, n, size, name));
  }
}

}  // namespace

void check_frame(const Frame& frame, const char* context) {
  const std::size_t n = grain_count(frame);
  check_length(context, "id", frame.id.size(), n);
  check_length(context, "y", frame.y.size(), n);
  check_length(context, "vx", frame.vx.size(), n);
  check_length(context, "vy", frame.vy.size(), n);
  check_length(context, "diameter", frame.diameter.size(), n);
  check_length(context, "phi", frame.phi.size(), n);
  if (has_forces(frame) || !frame.fy.empty()) {
    check_length(context, "fx", frame.fx.size(), n);
    check_length(context, "fy", frame.fy.size(), n);
  }
  if (has_spin(frame)) check_length(context, "omega", frame.omega.size(), n);
  if (has_moment(frame)) check_length(context, "moment (4 per grain)", frame.moment.size(), 4 * n);
  if (!frame.species.empty()) check_length(context, "species", frame.species.size(), n);
  if (!(frame.width > 0.0) || !std::isfinite(frame.width)) {
    throw Error(fmt::format("{}: frame width {} is not a positive number", context, frame.width));
  }
}

void check_read_frame(const Frame& f, const std::string& context) {
  check_frame(f, context.c_str());
  const std::size_t n = grain_count(f);
  auto fail = [&](std::size_t i, const std::string& why) {
    throw Error(fmt::format("{}: frame at step {}: grain {} (id {}): {}", context, f.step, i,
                            f.id[i], why));
  };
  auto finite = [&](std::size_t i, const std::vector<double>& v, const char* name) {
    if (!v.empty() && !std::isfinite(v[i])) fail(i, fmt::format("{} = {} is not finite", name, v[i]));
  };
  for (std::size_t i = 0; i < n; ++i) {
    finite(i, f.x, "x");
    finite(i, f.y, "y");
    finite(i, f.vx, "vx");
    finite(i, f.vy, "vy");
    finite(i, f.phi, "phi");
    finite(i, f.fx, "fx");
    finite(i, f.fy, "fy");
    finite(i, f.omega, "omega");
    for (std::size_t c = 0; c < 4 && has_moment(f); ++c)
      if (!std::isfinite(f.moment[4 * i + c]))
        fail(i, fmt::format("moment component {} = {} is not finite", c, f.moment[4 * i + c]));
    if (!(f.diameter[i] > 0) || !std::isfinite(f.diameter[i]))
      fail(i, fmt::format("diameter {} is not a finite positive number", f.diameter[i]));
    if (!f.species.empty() && f.species[i] != 0 && f.species[i] != 1)
      fail(i, fmt::format("species {} is not 0 (small) or 1 (large)", f.species[i]));
    if (f.id[i] < 0 || f.id[i] > max_frame_id)
      fail(i, fmt::format("id {} is not an integer from 0 to 2^53", f.id[i]));
  }
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return f.id[a] < f.id[b]; });
  for (std::size_t k = 1; k < n; ++k)
    if (f.id[order[k]] == f.id[order[k - 1]])
      fail(order[k], fmt::format("duplicate id (also grain {})", order[k - 1]));
}

Frame make_frame(std::size_t n, double width) {
  Frame frame;
  frame.width = width;
  frame.id.resize(n);
  for (std::size_t i = 0; i < n; ++i) frame.id[i] = static_cast<std::int64_t>(i);
  for (auto* column : {&frame.x, &frame.y, &frame.vx, &frame.vy, &frame.diameter, &frame.phi}) {
    column->assign(n, 0.0);
  }
  return frame;
}

}  // namespace shields::trajectory
