#include "shields/trajectory/frame.hpp"

#include <fmt/format.h>

#include <cmath>

#include "shields/model/error.hpp"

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
  if (!frame.species.empty()) check_length(context, "species", frame.species.size(), n);
  if (!(frame.width > 0.0) || !std::isfinite(frame.width)) {
    throw Error(fmt::format("{}: frame width {} is not a positive number", context, frame.width));
  }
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
