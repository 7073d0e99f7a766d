#include "shields/run/rest_window.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "shields/base/error.hpp"

namespace shields {

RestWindow::RestWindow(const Model& model)
    : T_(model.rest_window),
      a_thresh_(model.a_thresh),
      v_thresh_(model.v_thresh),
      steps_(model.rest_window > 0 ? std::max<std::int64_t>(
                                         1, std::llround(model.rest_window / model.dt))
                                   : 0) {
  if (on()) T_ = static_cast<double>(steps_) * model.dt;  // the block as it is stepped
}

void RestWindow::take(const Simulation& sim) {
  const State& s = sim.state();
  const std::size_t n = s.size();
  x_.resize(n), y_.resize(n), vx_.resize(n), vy_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(s.id[i]);
    x_[k] = s.x[i], y_[k] = s.y[i], vx_[k] = s.vx[i], vy_[k] = s.vy[i];
  }
  start_ = sim.step_count();
  fastest_ = sim.observables().max_speed;
}

void RestWindow::restart(const Simulation& sim) {
  if (!on()) return;
  take(sim);
  at_rest_ = false;
}

BlockMotion block_motion(const State& now, const std::vector<double>& x0,
                         const std::vector<double>& y0, const std::vector<double>& vx0,
                         const std::vector<double>& vy0, double T) {
  const double w = now.width;
  double d2 = 0, dv2 = 0;
  for (std::size_t i = 0; i < now.size(); ++i) {
    const auto k = static_cast<std::size_t>(now.id[i]);
    double dx = now.x[i] - x0[k];
    dx -= w * std::nearbyint(dx / w);
    const double dy = now.y[i] - y0[k];
    const double ux = now.vx[i] - vx0[k], uy = now.vy[i] - vy0[k];
    d2 = std::max(d2, dx * dx + dy * dy);
    dv2 = std::max(dv2, ux * ux + uy * uy);
  }
  return {std::sqrt(d2) / T, std::sqrt(dv2) / T};
}

bool block_at_rest(const BlockMotion& motion, double fastest, double T, double width,
                   double a_thresh, double v_thresh) {
  return fastest * T < 0.5 * width && motion.speed < v_thresh && motion.accel < a_thresh;
}

void RestWindow::after_step(const Simulation& sim) {
  if (!on()) return;
  fastest_ = std::max(fastest_, sim.observables().max_speed);
  if (sim.step_count() - start_ < steps_) return;
  const State& s = sim.state();
  const BlockMotion m = block_motion(s, x_, y_, vx_, vy_, T_);
  last_speed_ = m.speed;
  at_rest_ = block_at_rest(m, fastest_, T_, s.width, a_thresh_, v_thresh_);
  take(sim);
}

void RestWindow::save(io::CheckpointSection& s) const {
  s.put("start", start_);
  s.put("fastest", fastest_);
  s.put("at_rest", static_cast<std::int32_t>(at_rest_));
  s.put("last_speed", last_speed_);
  s.put_vector("x", x_);
  s.put_vector("y", y_);
  s.put_vector("vx", vx_);
  s.put_vector("vy", vy_);
}

void RestWindow::load(const io::CheckpointSection& s, std::size_t n) {
  start_ = s.get<std::int64_t>("start");
  fastest_ = s.get<double>("fastest");
  at_rest_ = s.get<std::int32_t>("at_rest") != 0;
  last_speed_ = s.get<double>("last_speed");
  x_ = s.get_vector<double>("x");
  y_ = s.get_vector<double>("y");
  vx_ = s.get_vector<double>("vx");
  vy_ = s.get_vector<double>("vy");
  for (const auto* v : {&x_, &y_, &vx_, &vy_})
    if (v->size() != n)
      throw Error(fmt::format("checkpoint section 'rest_window' is unusable: it holds {} grains "
                              "of a bed of {}", v->size(), n));
  if (!(start_ >= 0) || !std::isfinite(fastest_))
    throw Error("checkpoint section 'rest_window' is unusable: its block's start or speed is "
                "not a step or a finite speed");
}

}  // namespace shields
