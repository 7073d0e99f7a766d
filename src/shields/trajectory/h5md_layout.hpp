#pragma once
// Internal: the list of time-dependent H5MD elements shared by the writer and the reader.
#include <string>
#include <vector>

#include "shields/trajectory/frame.hpp"
#include "shields/trajectory/hdf5_util.hpp"

namespace shields::trajectory::detail {

enum class Quantity { kPosition, kVelocity, kId, kDiameter, kPhi, kForce, kAngularVelocity, kMoment,
                      kPressure, kTheta };

struct ElementSpec {
  Quantity quantity;
  std::string path;                // H5MD element group, e.g. /particles/all/position
  std::vector<hsize_t> item_dims;  // per-frame shape: {n, 2}, {n} or {} (scalar)
  bool is_integer;
  // The H5MD units module's `unit` attribute of the value dataset (docs/trajectory-formats.md);
  // nullptr for a dimensionless quantity or an index.
  const char* unit = nullptr;
};

// Elements in file order: position, velocity, id, diameter, phi, [force], [angular velocity],
// [moment, pressure], theta.
std::vector<ElementSpec> element_specs(hsize_t n, bool with_forces, bool with_spin,
                                       bool with_moment = false);

inline const char* kParticles = "/particles/all";
inline const char* kForcePath = "/particles/all/force";
inline const char* kSpinPath = "/particles/all/angular_velocity";
// output.grain_stress: M^i as [n][2][2] (xx, xy, yx, yy) and p_i = -tr(M^i)/2 (docs/model.md §5).
inline const char* kMomentPath = "/particles/all/moment";
inline const char* kPressurePath = "/particles/all/pressure";
inline const char* kPositionPath = "/particles/all/position";
// H5MD 1.1's species element, time-independent (the grains are stored in id order): a dataset
// of one integer per grain, 0 small, 1 large (docs/formats.md). Absent in older files.
inline const char* kSpeciesPath = "/particles/all/species";

// An opened element: its group and its step, time and value datasets.
struct Element {
  ElementSpec spec;
  H5Handle group, step, time, value;
};

Element open_element(hid_t file, const ElementSpec& spec);

// Row-major buffers holding one frame's data per quantity, for H5Dwrite/H5Dread.
struct FrameRows {
  std::vector<double> position, velocity, force, diameter, phi, angular_velocity, moment, pressure;
  std::vector<std::int64_t> id;
  double theta = 0.0;

  void* data(Quantity quantity);
  static FrameRows from_frame(const Frame& frame);
  void to_frame(Frame& frame) const;
  static FrameRows sized(std::size_t n, bool with_forces, bool with_spin, bool with_moment = false);
};

}  // namespace shields::trajectory::detail
