#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "shields/base/error.hpp"
#include "shields/base/durable_file.hpp"
#include "shields/trajectory/h5md.hpp"
#include "shields/trajectory/h5md_layout.hpp"
#include "shields/trajectory/isolated_read.hpp"
#include "shields/trajectory/text_io.hpp"

namespace shields::trajectory {

using namespace detail;

struct H5mdWriter::State {
  std::filesystem::path path;
  H5Handle file;  // declared first: closed last
  std::vector<Element> elements;
  std::size_t n = 0;
  double width = 0.0;
  bool with_forces = false;
  bool with_spin = false;
  bool with_moment = false;
  hsize_t frames = 0;
};

namespace {

hid_t memory_type(const ElementSpec& spec) {
  return spec.is_integer ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE;
}

void write_provenance(hid_t file, const H5mdProvenance& provenance) {
  H5Handle h5md = create_group(file, "/h5md");
  write_int_attribute(h5md.get(), "version", {1, 1});
  H5Handle author = create_group(h5md.get(), "author");
  write_string_attribute(author.get(), "name", provenance.author);
  if (!provenance.email.empty()) write_string_attribute(author.get(), "email", provenance.email);
  H5Handle creator = create_group(h5md.get(), "creator");
  write_string_attribute(creator.get(), "name", provenance.creator);
  write_string_attribute(creator.get(), "version", provenance.creator_version);
  // The units module: every value and time dataset with a dimension names its unit.
  H5Handle modules = create_group(h5md.get(), "modules");
  H5Handle units = create_group(modules.get(), "units");
  write_int_attribute(units.get(), "version", {1, 0});
  write_string_attribute(units.get(), "system",
                         "the model's units (docs/model.md §2): lengths D_s, times tau_s = "
                         "sqrt(D_s/g'), velocities V_s = sqrt(g' D_s), forces m_s g'");
}

void write_box(hid_t file, double width) {
  H5Handle box = create_group(file, std::string(kParticles) + "/box");
  write_int_attribute(box.get(), "dimension", {2});
  write_string_array_attribute(box.get(), "boundary", {"periodic", "none"});
  // No top boundary: the non-periodic y edge is unbounded.
  write_fixed_doubles(box.get(), "edges", {width, std::numeric_limits<double>::infinity()});
}

Element create_element(hid_t file, const ElementSpec& spec) {
  Element element{spec, create_group(file, spec.path), {}, {}, {}};
  const hid_t value_type = spec.is_integer ? H5T_STD_I64LE : H5T_IEEE_F64LE;
  element.step = create_extensible(element.group.get(), "step", H5T_STD_I64LE, {});
  element.time = create_extensible(element.group.get(), "time", H5T_IEEE_F64LE, {});
  element.value = create_extensible(element.group.get(), "value", value_type, spec.item_dims);
  write_string_attribute(element.time.get(), "unit", "tau_s");
  if (spec.unit) write_string_attribute(element.value.get(), "unit", spec.unit);
  return element;
}

// Leading frames of the element with step <= after_step, bounded by all three datasets' rows.
hsize_t frames_to_keep(const Element& element, std::int64_t after_step) {
  const auto steps = read_all_int64(element.step.get());
  auto kept = static_cast<hsize_t>(
      std::find_if(steps.begin(), steps.end(), [&](std::int64_t s) { return s > after_step; }) -
      steps.begin());
  kept = std::min(kept, dataset_dims(element.time.get())[0]);
  return std::min(kept, dataset_dims(element.value.get())[0]);
}

void check_matches(const Frame& frame, std::size_t n, double width, bool with_forces,
                   bool with_spin, bool with_moment, const std::filesystem::path& path) {
  check_frame(frame, path.string().c_str());
  if (grain_count(frame) != n) {
    throw Error(fmt::format("{}: frame has {} grains, file was opened for {}", path.string(),
                            grain_count(frame), n));
  }
  if (frame.width != width) {
    throw Error(fmt::format("{}: frame width {} differs from the file's box width {}",
                            path.string(), frame.width, width));
  }
  if (has_forces(frame) != with_forces) {
    throw Error(fmt::format("{}: frame {} forces but the file was opened {} them", path.string(),
                            has_forces(frame) ? "has" : "lacks", with_forces ? "with" : "without"));
  }
  if (has_spin(frame) != with_spin) {
    throw Error(fmt::format("{}: frame {} angular velocities but the file was opened {} them",
                            path.string(), has_spin(frame) ? "has" : "lacks",
                            with_spin ? "with" : "without"));
  }
  if (has_moment(frame) != with_moment) {
    throw Error(fmt::format("{}: frame {} grain moments but the file was opened {} them",
                            path.string(), has_moment(frame) ? "has" : "lacks",
                            with_moment ? "with" : "without"));
  }
}

}  // namespace

H5mdWriter::H5mdWriter() = default;
H5mdWriter::~H5mdWriter() = default;
H5mdWriter::H5mdWriter(H5mdWriter&&) noexcept = default;
H5mdWriter& H5mdWriter::operator=(H5mdWriter&&) noexcept = default;

void H5mdWriter::open(const std::filesystem::path& path, std::size_t n, double width,
                      const H5mdProvenance& provenance, bool with_forces, bool with_spin,
                      bool with_moment) {
  close();
  if (n == 0) throw Error(path.string() + ": H5MD file needs at least one grain");
  if (!(width > 0.0) || !std::isfinite(width)) {
    throw Error(fmt::format("{}: width {} is not positive", path.string(), width));
  }
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are thrown with their message, not printed
  auto state = std::make_unique<State>();
  state->path = path;
  const H5Handle creation = untimed(H5P_FILE_CREATE);
  state->file = check_id(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, creation.get(), H5P_DEFAULT),
                         H5Fclose, "cannot create " + path.string());
  write_provenance(state->file.get(), provenance);
  write_box(state->file.get(), width);
  for (const auto& spec : element_specs(n, with_forces, with_spin, with_moment)) {
    state->elements.push_back(create_element(state->file.get(), spec));
  }
  state->n = n;
  state->width = width;
  state->with_forces = with_forces;
  state->with_spin = with_spin;
  state->with_moment = with_moment;
  check_status(H5Fflush(state->file.get(), H5F_SCOPE_GLOBAL), "flush " + path.string());
  state_ = std::move(state);
}

// Opens an existing shields H5MD file and reads what appending needs: the grain count, width,
// optional elements and the frames with step <= after_step. Read-only in the isolated probe.
std::unique_ptr<H5mdWriter::State> H5mdWriter::open_existing(const std::filesystem::path& path,
                                                             std::int64_t after_step,
                                                             unsigned access) {
  auto state = std::make_unique<State>();
  state->path = path;
  state->file = check_id(H5Fopen(path.c_str(), access, H5P_DEFAULT), H5Fclose,
                         "cannot open " + path.string());
  const hid_t file = state->file.get();
  if (!link_exists(file, "/h5md") || !link_exists(file, kPositionPath)) {
    throw Error(path.string() + ": not an H5MD file written by shields (no /h5md or position)");
  }
  H5Handle position = open_dataset(file, std::string(kPositionPath) + "/value");
  const auto dims = dataset_dims(position.get());
  if (dims.size() != 3 || dims[2] != 2) throw Error(path.string() + ": position is not [F][n][2]");
  H5Handle edges = open_dataset(file, std::string(kParticles) + "/box/edges");
  state->n = dims[1];
  state->width = read_all_doubles(edges.get()).at(0);
  state->with_forces = link_exists(file, kForcePath);
  state->with_spin = link_exists(file, kSpinPath);
  state->with_moment = link_exists(file, kMomentPath);
  hsize_t kept = std::numeric_limits<hsize_t>::max();
  for (const auto& spec :
       element_specs(state->n, state->with_forces, state->with_spin, state->with_moment)) {
    state->elements.push_back(open_element(file, spec));
    kept = std::min(kept, frames_to_keep(state->elements.back(), after_step));
  }
  state->frames = kept;
  return state;
}

std::size_t H5mdWriter::open_append(const std::filesystem::path& path, std::int64_t after_step,
                                    std::optional<std::size_t> expected) {
  close();
  check_input_file(path, "H5MD file to append to");  // regular files only, without blocking
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (H5Fis_hdf5(path.c_str()) <= 0) throw Error(path.string() + ": not an HDF5 file");
  isolated_read(path, [&] { open_existing(path, after_step, H5F_ACC_RDONLY); });
  auto state = open_existing(path, after_step, H5F_ACC_RDWR);
  detail::check_frames_kept(path, state->frames, expected, after_step);
  for (auto& element : state->elements) {
    for (hid_t dataset : {element.step.get(), element.time.get(), element.value.get()}) {
      set_rows(dataset, state->frames);
    }
  }
  check_status(H5Fflush(state->file.get(), H5F_SCOPE_GLOBAL), "flush " + path.string());
  const auto kept = state->frames;
  state_ = std::move(state);
  return kept;
}

void H5mdWriter::append(const Frame& frame) {
  if (!state_) throw Error("H5MD writer: append() before open()");
  State& s = *state_;
  check_matches(frame, s.n, s.width, s.with_forces, s.with_spin, s.with_moment, s.path);
  if (!frame.species.empty() && !link_exists(s.file.get(), kSpeciesPath))
    write_fixed_int64(s.file.get(), kSpeciesPath, frame.species);
  FrameRows rows = FrameRows::from_frame(frame);
  for (auto& element : s.elements) {
    write_row(element.step.get(), H5T_NATIVE_INT64, s.frames, &frame.step);
    write_row(element.time.get(), H5T_NATIVE_DOUBLE, s.frames, &frame.time);
    write_row(element.value.get(), memory_type(element.spec), s.frames,
              rows.data(element.spec.quantity));
  }
  s.frames += 1;
  check_status(H5Fflush(s.file.get(), H5F_SCOPE_GLOBAL), "flush " + s.path.string());
}

void H5mdWriter::close() {
  if (state_) H5Fflush(state_->file.get(), H5F_SCOPE_GLOBAL);
  state_.reset();
}

bool H5mdWriter::is_open() const {
  return state_ != nullptr;
}

std::size_t H5mdWriter::frame_count() const {
  return state_ ? state_->frames : 0;
}

}  // namespace shields::trajectory
