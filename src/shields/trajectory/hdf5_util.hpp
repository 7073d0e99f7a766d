#pragma once
// Internal: thin RAII and helper layer over the HDF5 C API for the H5MD writer and reader.
#include <hdf5.h>

#include <string>
#include <vector>

namespace shields::trajectory::detail {

// Owns one HDF5 identifier and closes it with the matching H5?close function.
class H5Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  H5Handle() = default;
  H5Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  H5Handle(const H5Handle&) = delete;
  H5Handle& operator=(const H5Handle&) = delete;
  H5Handle(H5Handle&& other) noexcept;
  H5Handle& operator=(H5Handle&& other) noexcept;
  ~H5Handle() { reset(); }

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset();

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// Throws shields::Error "HDF5: what" when id < 0; otherwise wraps it.
H5Handle check_id(hid_t id, H5Handle::Closer closer, const std::string& what);
void check_status(herr_t status, const std::string& what);

// Object-creation properties (H5P_FILE_CREATE, H5P_GROUP_CREATE, H5P_DATASET_CREATE) without
// modification times in the object headers, so that two identical runs write identical bytes.
H5Handle untimed(hid_t property_class);
H5Handle create_group(hid_t parent, const std::string& path);
H5Handle open_group(hid_t parent, const std::string& path);
H5Handle open_dataset(hid_t parent, const std::string& path);
bool link_exists(hid_t parent, const std::string& path);

void write_string_attribute(hid_t object, const std::string& name, const std::string& value);
void write_string_array_attribute(hid_t object, const std::string& name,
                                  const std::vector<std::string>& values);
void write_int_attribute(hid_t object, const std::string& name, const std::vector<int>& values);

// A fixed dataset of doubles, 1-D.
void write_fixed_doubles(hid_t parent, const std::string& name, const std::vector<double>& values);
void write_fixed_int64(hid_t parent, const std::string& name, const std::vector<std::int64_t>& values);
std::vector<double> read_all_doubles(hid_t dataset);
std::vector<std::int64_t> read_all_int64(hid_t dataset);

// Extensible dataset [0][item_dims...], chunked one row at a time (rows of 256 for scalars).
H5Handle create_extensible(hid_t parent, const std::string& name, hid_t type,
                           const std::vector<hsize_t>& item_dims);
// Current extent of the dataset.
std::vector<hsize_t> dataset_dims(hid_t dataset);
void set_rows(hid_t dataset, hsize_t rows);
// Writes row `index` (growing the dataset to index + 1 rows) / reads row `index` into a buffer
// of shape `item_dims` (a scalar: {}); a dataset whose rows have another shape is refused
// (shields::Error naming it), so that a malformed file cannot overrun the buffer.
void write_row(hid_t dataset, hid_t memory_type, hsize_t index, const void* data);
void read_row(hid_t dataset, hid_t memory_type, hsize_t index, void* data,
              const std::vector<hsize_t>& item_dims, const std::string& name);

}  // namespace shields::trajectory::detail
