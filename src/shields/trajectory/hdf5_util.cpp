#include "shields/trajectory/hdf5_util.hpp"

#include <algorithm>
#include <utility>

#include <fmt/format.h>

#include "shields/base/error.hpp"

namespace shields::trajectory::detail {

namespace {
// Before any HDF5 call: no exit handler of HDF5's own. Every file this library opens is closed by
// its owner; HDF5 1.10's handler would close again a file whose close already failed (a full
// disk) and crash the process (a Python interpreter included) after the error was reported.
const bool hdf5_without_exit_handler = (H5dont_atexit(), true);
}  // namespace

H5Handle::H5Handle(H5Handle&& other) noexcept
    : id_(std::exchange(other.id_, H5I_INVALID_HID)), closer_(other.closer_) {}

H5Handle& H5Handle::operator=(H5Handle&& other) noexcept {
  if (this != &other) {
    reset();
    id_ = std::exchange(other.id_, H5I_INVALID_HID);
    closer_ = other.closer_;
  }
  return *this;
}

void H5Handle::reset() {
  if (id_ >= 0 && closer_ != nullptr) closer_(id_);
  id_ = H5I_INVALID_HID;
}

H5Handle check_id(hid_t id, H5Handle::Closer closer, const std::string& what) {
  if (id < 0) throw Error("HDF5: " + what);
  return H5Handle(id, closer);
}

void check_status(herr_t status, const std::string& what) {
  if (status < 0) throw Error("HDF5: " + what);
}

H5Handle untimed(hid_t property_class) {
  H5Handle properties = check_id(H5Pcreate(property_class), H5Pclose, "creation properties");
  check_status(H5Pset_obj_track_times(properties.get(), 0), "object times");
  return properties;
}

H5Handle create_group(hid_t parent, const std::string& path) {
  H5Handle links = check_id(H5Pcreate(H5P_LINK_CREATE), H5Pclose, "link property list");
  check_status(H5Pset_create_intermediate_group(links.get(), 1), "intermediate groups");
  H5Handle properties = untimed(H5P_GROUP_CREATE);
  return check_id(H5Gcreate2(parent, path.c_str(), links.get(), properties.get(), H5P_DEFAULT),
                  H5Gclose, "cannot create group " + path);
}

H5Handle open_group(hid_t parent, const std::string& path) {
  return check_id(H5Gopen2(parent, path.c_str(), H5P_DEFAULT), H5Gclose,
                  "cannot open group " + path);
}

H5Handle open_dataset(hid_t parent, const std::string& path) {
  return check_id(H5Dopen2(parent, path.c_str(), H5P_DEFAULT), H5Dclose,
                  "cannot open dataset " + path);
}

bool link_exists(hid_t parent, const std::string& path) {
  // H5Lexists needs every intermediate link to exist: walk the path one component at a time.
  std::size_t end = 0;
  while (end != std::string::npos) {
    end = path.find('/', end + 1);
    if (H5Lexists(parent, path.substr(0, end).c_str(), H5P_DEFAULT) <= 0) return false;
  }
  return true;
}

namespace {

H5Handle string_type(std::size_t size) {
  H5Handle type = check_id(H5Tcopy(H5T_C_S1), H5Tclose, "string type");
  check_status(H5Tset_size(type.get(), std::max<std::size_t>(size, 1)), "string size");
  check_status(H5Tset_strpad(type.get(), H5T_STR_NULLTERM), "string padding");
  return type;
}

void write_attribute(hid_t object, const std::string& name, hid_t type, hid_t space,
                     const void* data) {
  H5Handle attribute =
      check_id(H5Acreate2(object, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
               "cannot create attribute " + name);
  check_status(H5Awrite(attribute.get(), type, data), "cannot write attribute " + name);
}

}  // namespace

void write_string_attribute(hid_t object, const std::string& name, const std::string& value) {
  H5Handle type = string_type(value.size() + 1);
  H5Handle space = check_id(H5Screate(H5S_SCALAR), H5Sclose, "scalar space");
  write_attribute(object, name, type.get(), space.get(), value.c_str());
}

void write_string_array_attribute(hid_t object, const std::string& name,
                                  const std::vector<std::string>& values) {
  std::size_t size = 1;
  for (const auto& v : values) size = std::max(size, v.size() + 1);
  std::vector<char> buffer(size * values.size(), '\0');
  for (std::size_t k = 0; k < values.size(); ++k) {
    std::copy(values[k].begin(), values[k].end(), buffer.begin() + k * size);
  }
  H5Handle type = string_type(size);
  const hsize_t count = values.size();
  H5Handle space = check_id(H5Screate_simple(1, &count, nullptr), H5Sclose, "array space");
  write_attribute(object, name, type.get(), space.get(), buffer.data());
}

void write_int_attribute(hid_t object, const std::string& name, const std::vector<int>& values) {
  H5Handle space;
  if (values.size() == 1) {
    space = check_id(H5Screate(H5S_SCALAR), H5Sclose, "scalar space");
  } else {
    const hsize_t count = values.size();
    space = check_id(H5Screate_simple(1, &count, nullptr), H5Sclose, "array space");
  }
  write_attribute(object, name, H5T_NATIVE_INT, space.get(), values.data());
}

namespace {

void write_fixed(hid_t parent, const std::string& name, hid_t file_type, hid_t memory_type,
                 hsize_t count, const void* values) {
  H5Handle space = check_id(H5Screate_simple(1, &count, nullptr), H5Sclose, "array space");
  H5Handle properties = untimed(H5P_DATASET_CREATE);
  H5Handle dataset = check_id(H5Dcreate2(parent, name.c_str(), file_type, space.get(),
                                         H5P_DEFAULT, properties.get(), H5P_DEFAULT),
                              H5Dclose, "cannot create dataset " + name);
  check_status(H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values),
               "cannot write dataset " + name);
}

}  // namespace

void write_fixed_doubles(hid_t parent, const std::string& name, const std::vector<double>& values) {
  write_fixed(parent, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values.size(), values.data());
}

void write_fixed_int64(hid_t parent, const std::string& name,
                       const std::vector<std::int64_t>& values) {
  write_fixed(parent, name, H5T_STD_I64LE, H5T_NATIVE_INT64, values.size(), values.data());
}

std::vector<hsize_t> dataset_dims(hid_t dataset) {
  H5Handle space = check_id(H5Dget_space(dataset), H5Sclose, "dataset space");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  check_status(rank, "dataset rank");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  check_status(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr), "dataset extent");
  return dims;
}

namespace {

template <class T>
std::vector<T> read_all(hid_t dataset, hid_t memory_type) {
  hsize_t count = 1;
  for (hsize_t d : dataset_dims(dataset)) count *= d;
  std::vector<T> values(count);
  if (count > 0) {
    check_status(H5Dread(dataset, memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
                 "cannot read dataset");
  }
  return values;
}

// Selects row `index` of the dataset's current extent; returns {file space, memory space}.
std::pair<H5Handle, H5Handle> select_row(hid_t dataset, hsize_t index) {
  const auto dims = dataset_dims(dataset);
  std::vector<hsize_t> start(dims.size(), 0);
  std::vector<hsize_t> count = dims;
  start[0] = index;
  count[0] = 1;
  H5Handle file_space = check_id(H5Dget_space(dataset), H5Sclose, "dataset space");
  check_status(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr,
                                   count.data(), nullptr),
               "row selection");
  H5Handle memory_space =
      check_id(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr), H5Sclose,
               "row space");
  return {std::move(file_space), std::move(memory_space)};
}

}  // namespace

std::vector<double> read_all_doubles(hid_t dataset) {
  return read_all<double>(dataset, H5T_NATIVE_DOUBLE);
}

std::vector<std::int64_t> read_all_int64(hid_t dataset) {
  return read_all<std::int64_t>(dataset, H5T_NATIVE_INT64);
}

H5Handle create_extensible(hid_t parent, const std::string& name, hid_t type,
                           const std::vector<hsize_t>& item_dims) {
  std::vector<hsize_t> dims{0};
  std::vector<hsize_t> max_dims{H5S_UNLIMITED};
  std::vector<hsize_t> chunk{item_dims.empty() ? hsize_t{256} : hsize_t{1}};
  for (hsize_t d : item_dims) {
    dims.push_back(d);
    max_dims.push_back(d);
    chunk.push_back(d);
  }
  const int rank = static_cast<int>(dims.size());
  H5Handle space =
      check_id(H5Screate_simple(rank, dims.data(), max_dims.data()), H5Sclose, "extensible space");
  H5Handle properties = untimed(H5P_DATASET_CREATE);
  check_status(H5Pset_chunk(properties.get(), rank, chunk.data()), "chunk size");
  return check_id(H5Dcreate2(parent, name.c_str(), type, space.get(), H5P_DEFAULT, properties.get(),
                             H5P_DEFAULT),
                  H5Dclose, "cannot create dataset " + name);
}

void set_rows(hid_t dataset, hsize_t rows) {
  auto dims = dataset_dims(dataset);
  dims[0] = rows;
  check_status(H5Dset_extent(dataset, dims.data()), "cannot resize dataset");
}

void write_row(hid_t dataset, hid_t memory_type, hsize_t index, const void* data) {
  set_rows(dataset, index + 1);
  auto [file_space, memory_space] = select_row(dataset, index);
  check_status(
      H5Dwrite(dataset, memory_type, memory_space.get(), file_space.get(), H5P_DEFAULT, data),
      "cannot write row");
}

void read_row(hid_t dataset, hid_t memory_type, hsize_t index, void* data,
              const std::vector<hsize_t>& item_dims, const std::string& name) {
  const auto dims = dataset_dims(dataset);
  if (dims.empty() || !std::equal(dims.begin() + 1, dims.end(), item_dims.begin(), item_dims.end())) {
    std::string shape, expected;
    for (std::size_t k = 1; k < dims.size(); ++k) shape += fmt::format("[{}]", dims[k]);
    for (hsize_t d : item_dims) expected += fmt::format("[{}]", d);
    throw Error(fmt::format("HDF5: {} has rows of shape {}{}, expected {}", name,
                            dims.empty() ? "(no rows)" : "", shape.empty() ? "scalar" : shape,
                            expected.empty() ? "scalar" : expected));
  }
  if (index >= dims[0]) throw Error(fmt::format("HDF5: {}: row index past the end", name));
  auto [file_space, memory_space] = select_row(dataset, index);
  check_status(
      H5Dread(dataset, memory_type, memory_space.get(), file_space.get(), H5P_DEFAULT, data),
      "cannot read row");
}

}  // namespace shields::trajectory::detail
