#include "shields/trajectory/h5md_layout.hpp"

namespace shields::trajectory::detail {

std::vector<ElementSpec> element_specs(hsize_t n, bool with_forces, bool with_spin,
                                       bool with_moment) {
  std::vector<ElementSpec> specs = {
      {Quantity::kPosition, kPositionPath, {n, 2}, false, "D_s"},
      {Quantity::kVelocity, "/particles/all/velocity", {n, 2}, false, "V_s"},
      {Quantity::kId, "/particles/all/id", {n}, true},
      {Quantity::kDiameter, "/particles/all/diameter", {n}, false, "D_s"},
      {Quantity::kPhi, "/particles/all/phi", {n}, false},
  };
  if (with_forces) specs.push_back({Quantity::kForce, kForcePath, {n, 2}, false, "m_s g'"});
  if (with_spin) specs.push_back({Quantity::kAngularVelocity, kSpinPath, {n}, false, "rad/tau_s"});
  if (with_moment) {
    specs.push_back({Quantity::kMoment, kMomentPath, {n, 2, 2}, false, "m_s g'"});
    specs.push_back({Quantity::kPressure, kPressurePath, {n}, false, "m_s g'"});
  }
  specs.push_back({Quantity::kTheta, "/observables/theta", {}, false});
  return specs;
}

Element open_element(hid_t file, const ElementSpec& spec) {
  Element element{spec, open_group(file, spec.path), {}, {}, {}};
  element.step = open_dataset(element.group.get(), "step");
  element.time = open_dataset(element.group.get(), "time");
  element.value = open_dataset(element.group.get(), "value");
  return element;
}

namespace {

std::vector<double> interleave(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> pairs(2 * a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    pairs[2 * i] = a[i];
    pairs[2 * i + 1] = b[i];
  }
  return pairs;
}

void split(const std::vector<double>& pairs, std::vector<double>& a, std::vector<double>& b) {
  a.resize(pairs.size() / 2);
  b.resize(pairs.size() / 2);
  for (std::size_t i = 0; i < a.size(); ++i) {
    a[i] = pairs[2 * i];
    b[i] = pairs[2 * i + 1];
  }
}

}  // namespace

void* FrameRows::data(Quantity quantity) {
  switch (quantity) {
    case Quantity::kPosition:
      return position.data();
    case Quantity::kVelocity:
      return velocity.data();
    case Quantity::kId:
      return id.data();
    case Quantity::kDiameter:
      return diameter.data();
    case Quantity::kPhi:
      return phi.data();
    case Quantity::kForce:
      return force.data();
    case Quantity::kAngularVelocity:
      return angular_velocity.data();
    case Quantity::kMoment:
      return moment.data();
    case Quantity::kPressure:
      return pressure.data();
    case Quantity::kTheta:
      return &theta;
  }
  return nullptr;
}

FrameRows FrameRows::from_frame(const Frame& frame) {
  FrameRows rows;
  rows.position = interleave(frame.x, frame.y);
  rows.velocity = interleave(frame.vx, frame.vy);
  if (has_forces(frame)) rows.force = interleave(frame.fx, frame.fy);
  rows.id = frame.id;
  rows.diameter = frame.diameter;
  rows.phi = frame.phi;
  rows.angular_velocity = frame.omega;
  rows.moment = frame.moment;
  if (has_moment(frame)) {
    rows.pressure.resize(grain_count(frame));
    for (std::size_t k = 0; k < rows.pressure.size(); ++k) rows.pressure[k] = grain_pressure(frame, k);
  }
  rows.theta = frame.theta;
  return rows;
}

FrameRows FrameRows::sized(std::size_t n, bool with_forces, bool with_spin, bool with_moment) {
  FrameRows rows;
  rows.position.resize(2 * n);
  rows.velocity.resize(2 * n);
  if (with_forces) rows.force.resize(2 * n);
  if (with_spin) rows.angular_velocity.resize(n);
  if (with_moment) rows.moment.resize(4 * n), rows.pressure.resize(n);
  rows.id.resize(n);
  rows.diameter.resize(n);
  rows.phi.resize(n);
  return rows;
}

void FrameRows::to_frame(Frame& frame) const {
  split(position, frame.x, frame.y);
  split(velocity, frame.vx, frame.vy);
  if (!force.empty()) split(force, frame.fx, frame.fy);
  frame.id = id;
  frame.diameter = diameter;
  frame.phi = phi;
  frame.omega = angular_velocity;
  frame.moment = moment;  // the pressure is -tr(M^i)/2 of it (grain_pressure)
  frame.theta = theta;
}

}  // namespace shields::trajectory::detail
