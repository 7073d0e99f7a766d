#include <fmt/format.h>

#include "shields/base/error.hpp"
#include "shields/base/durable_file.hpp"
#include "shields/trajectory/h5md.hpp"
#include "shields/trajectory/h5md_layout.hpp"
#include "shields/trajectory/isolated_read.hpp"

namespace shields::trajectory {

using namespace detail;

namespace {

H5Handle open_for_reading(const std::filesystem::path& path) {
  check_input_file(path, "H5MD file");  // regular files only, opened without blocking
  if (H5Fis_hdf5(path.c_str()) <= 0) throw Error(path.string() + ": not an HDF5 file");
  H5Handle file = check_id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose,
                           "cannot open " + path.string());
  if (!link_exists(file.get(), kPositionPath)) {
    throw Error(path.string() + ": no " + std::string(kPositionPath) + " element");
  }
  return file;
}

// The frames of position/value, which its step and time arrays must number as many of (the
// writer extends the three together).
std::size_t frame_count_unisolated(const std::filesystem::path& path) {
  H5Handle file = open_for_reading(path);
  H5Handle value = open_dataset(file.get(), std::string(kPositionPath) + "/value");
  const auto dims = dataset_dims(value.get());
  if (dims.size() != 3 || dims[2] != 2)
    throw Error(fmt::format("{}: {}/value is not a [frames][grains][2] array", path.string(),
                            kPositionPath));
  for (const char* name : {"step", "time"}) {
    H5Handle a = open_dataset(file.get(), std::string(kPositionPath) + "/" + name);
    const auto n = dataset_dims(a.get());
    if (n.size() != 1 || n[0] != dims[0])
      throw Error(fmt::format("{}: {}/{} holds {} entries for the {} frames of {}/value",
                              path.string(), kPositionPath, name, n.empty() ? 0 : n[0], dims[0],
                              kPositionPath));
  }
  return dims[0];
}

Frame read_frame_unisolated(const std::filesystem::path& path, std::size_t index) {
  H5Handle file = open_for_reading(path);
  const Element position =
      open_element(file.get(), {Quantity::kPosition, kPositionPath, {}, false});
  const auto dims = dataset_dims(position.value.get());
  if (dims.size() != 3 || dims[2] != 2)
    throw Error(fmt::format("{}: {}/value is not a [frames][grains][2] array", path.string(),
                            kPositionPath));
  if (index >= dims[0])
    throw Error(fmt::format("{}: no frame {} (file holds {})", path.string(), index, dims[0]));
  // A corrupt or hostile header can claim any extent: the frame's buffers (about 80 bytes per
  // grain) are only allocated for rows the file can hold, its stored position bytes allowing for
  // up to 1000:1 compression (rows never written are not stored at all).
  const double stored = static_cast<double>(H5Dget_storage_size(position.value.get()));
  const double claimed = static_cast<double>(dims[0]) * static_cast<double>(dims[1]) * 16.0;
  if (claimed > 1000.0 * stored + 1e6)
    throw Error(
        fmt::format("{}: {}/value claims {} frames of {} grains, but the file stores {} "
                    "bytes of positions",
                    path.string(), kPositionPath, dims[0], dims[1], stored));
  const bool with_forces = link_exists(file.get(), kForcePath);
  const bool with_spin = link_exists(file.get(), kSpinPath);
  const bool with_moment = link_exists(file.get(), kMomentPath);
  FrameRows rows = FrameRows::sized(dims[1], with_forces, with_spin, with_moment);
  Frame frame;
  read_row(position.step.get(), H5T_NATIVE_INT64, index, &frame.step, {},
           std::string(kPositionPath) + "/step");
  read_row(position.time.get(), H5T_NATIVE_DOUBLE, index, &frame.time, {},
           std::string(kPositionPath) + "/time");
  for (const auto& spec : element_specs(dims[1], with_forces, with_spin, with_moment)) {
    const Element element = open_element(file.get(), spec);
    read_row(element.value.get(), spec.is_integer ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE, index,
             rows.data(spec.quantity), spec.item_dims, spec.path + "/value");
  }
  rows.to_frame(frame);
  if (link_exists(file.get(), kSpeciesPath)) {
    H5Handle species = open_dataset(file.get(), kSpeciesPath);
    frame.species = read_all_int64(species.get());
    if (frame.species.size() != dims[1])
      throw Error(fmt::format("{}: {} holds {} values for {} grains", path.string(), kSpeciesPath,
                              frame.species.size(), dims[1]));
  }
  H5Handle edges = open_dataset(file.get(), std::string(kParticles) + "/box/edges");
  frame.width = read_all_doubles(edges.get()).at(0);
  check_read_frame(frame, path.string());
  return frame;
}

}  // namespace

std::size_t h5md_frame_count(const std::filesystem::path& path) {
  isolated_read(path, [&] { frame_count_unisolated(path); });
  return frame_count_unisolated(path);
}

Frame read_h5md_frame(const std::filesystem::path& path, std::size_t index) {
  isolated_read(path, [&] { read_frame_unisolated(path, index); });
  return read_frame_unisolated(path, index);
}

}  // namespace shields::trajectory
