#include "shields/trajectory/h5md.hpp"

#include <gtest/gtest.h>

#include "shields/trajectory/hdf5_util.hpp"
#include "trajectory_test_support.hpp"

namespace shields::trajectory {
namespace {

using testing::ScratchDir;
using testing::synthetic_frame;

constexpr std::size_t kGrains = 50;

// Reads the file with h5py and prints every value of interest as float.hex(), frame by frame.
constexpr const char* kReadBackScript = R"PY(
import sys, h5py
f = h5py.File(sys.argv[1], "r")
h = lambda values: " ".join(float(v).hex() for v in values)
print("version", *f["h5md"].attrs["version"])
print("author", f["h5md/author"].attrs["name"].decode())
print("creator", f["h5md/creator"].attrs["name"].decode(), f["h5md/creator"].attrs["version"].decode())
box = f["particles/all/box"]
print("dimension", int(box.attrs["dimension"]))
print("boundary", *[b.decode() for b in box.attrs["boundary"]])
print("edges", h(box["edges"][()]))
pos = f["particles/all/position"]
print("shape", *pos["value"].shape)
print("maxshape", *["None" if m is None else m for m in pos["value"].maxshape])
print("chunked", pos["value"].chunks is not None)
print("step", *pos["step"][()])
print("time", h(pos["time"][()]))
for k in range(pos["value"].shape[0]):
    print(f"position{k}", h(pos["value"][k].ravel()))
    print(f"velocity{k}", h(f["particles/all/velocity/value"][k].ravel()))
    print(f"diameter{k}", h(f["particles/all/diameter/value"][k]))
    print(f"phi{k}", h(f["particles/all/phi/value"][k]))
    print(f"id{k}", *f["particles/all/id/value"][k])
    print(f"force{k}", h(f["particles/all/force/value"][k].ravel()))
print("theta", h(f["observables/theta/value"][()]))
)PY";

void expect_hex_equal(const std::vector<std::string>& hex, const std::vector<double>& expected,
                      const std::string& what) {
  ASSERT_EQ(hex.size(), expected.size()) << what;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(testing::from_hex(hex[i]), expected[i]) << what << " entry " << i;
  }
}

std::vector<double> interleaved(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> out;
  for (std::size_t i = 0; i < a.size(); ++i) {
    out.push_back(a[i]);
    out.push_back(b[i]);
  }
  return out;
}

std::vector<Frame> frames_with_forces(std::size_t count) {
  std::vector<Frame> frames;
  for (std::size_t k = 0; k < count; ++k) frames.push_back(synthetic_frame(kGrains, k + 1, true));
  return frames;
}

TEST(H5md, ThreeFramesReadBackWithH5pyToFullPrecision) {
  ScratchDir dir;
  const auto path = dir / "run.h5";
  const auto frames = frames_with_forces(3);
  H5mdWriter writer;
  writer.open(path, kGrains, frames[0].width, {"Ada Tester", "ada@example.org", "shields", "0.1.0"},
              true);
  for (const auto& frame : frames) writer.append(frame);
  EXPECT_EQ(writer.frame_count(), 3u);
  // Read while the writer is still open: every frame must already be flushed. (HDF5 locks a
  // file open for writing; readers of a live file switch the lock off.)
  const auto result = testing::run_python(dir, kReadBackScript, testing::quoted(path),
                                          "HDF5_USE_FILE_LOCKING=FALSE");
  writer.close();
  ASSERT_EQ(result.status, 0) << result.output;
  auto table = testing::parse_keyed_lines(result.output);
  EXPECT_EQ(table["version"], (std::vector<std::string>{"1", "1"}));
  EXPECT_EQ(table["author"], (std::vector<std::string>{"Ada", "Tester"}));
  EXPECT_EQ(table["creator"], (std::vector<std::string>{"shields", "0.1.0"}));
  EXPECT_EQ(table["dimension"], (std::vector<std::string>{"2"}));
  EXPECT_EQ(table["boundary"], (std::vector<std::string>{"periodic", "none"}));
  ASSERT_EQ(table["edges"].size(), 2u);
  EXPECT_EQ(testing::from_hex(table["edges"][0]), frames[0].width);
  EXPECT_EQ(table["shape"], (std::vector<std::string>{"3", "50", "2"}));
  EXPECT_EQ(table["maxshape"], (std::vector<std::string>{"None", "50", "2"}));
  EXPECT_EQ(table["chunked"], (std::vector<std::string>{"True"}));
  EXPECT_EQ(table["step"], (std::vector<std::string>{"10", "20", "30"}));
  std::vector<double> times, thetas;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Frame& f = frames[k];
    const auto key = std::to_string(k);
    times.push_back(f.time);
    thetas.push_back(f.theta);
    expect_hex_equal(table["position" + key], interleaved(f.x, f.y), "position" + key);
    expect_hex_equal(table["velocity" + key], interleaved(f.vx, f.vy), "velocity" + key);
    expect_hex_equal(table["force" + key], interleaved(f.fx, f.fy), "force" + key);
    expect_hex_equal(table["diameter" + key], f.diameter, "diameter" + key);
    expect_hex_equal(table["phi" + key], f.phi, "phi" + key);
    ASSERT_EQ(table["id" + key].size(), kGrains);
    for (std::size_t i = 0; i < kGrains; ++i) EXPECT_EQ(std::stoll(table["id" + key][i]), f.id[i]);
  }
  expect_hex_equal(table["time"], times, "time");
  expect_hex_equal(table["theta"], thetas, "theta");
}

void expect_same_frame(const Frame& a, const Frame& b) {
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.theta, b.theta);
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.vx, b.vx);
  EXPECT_EQ(a.vy, b.vy);
  EXPECT_EQ(a.diameter, b.diameter);
  EXPECT_EQ(a.phi, b.phi);
  EXPECT_EQ(a.fx, b.fx);
  EXPECT_EQ(a.fy, b.fy);
}

TEST(H5md, CppReaderReturnsTheWrittenFrames) {
  ScratchDir dir;
  const auto path = dir / "run.h5";
  const auto frames = frames_with_forces(3);
  H5mdWriter writer;
  writer.open(path, kGrains, frames[0].width, {}, true);
  for (const auto& frame : frames) writer.append(frame);
  writer.close();
  ASSERT_EQ(h5md_frame_count(path), 3u);
  for (std::size_t k = 0; k < frames.size(); ++k)
    expect_same_frame(read_h5md_frame(path, k), frames[k]);
  EXPECT_THROW(read_h5md_frame(path, 3), std::runtime_error);
}

// Every dataset and attribute of the file, values as float.hex() or repr, in a fixed order.
constexpr const char* kDumpScript = R"PY(
import sys, h5py, numpy as np
def text(v):
    a = np.asarray(v)
    if a.dtype.kind == "f":
        return " ".join(float(x).hex() for x in a.ravel())
    return repr(a.tolist())
def visit(name, obj):
    for key in sorted(obj.attrs):
        print(f"{name}@{key} {obj.attrs[key].dtype} {text(obj.attrs[key])}")
    if isinstance(obj, h5py.Dataset):
        print(f"{name} {obj.dtype} {obj.shape} {obj.maxshape} {obj.chunks} {text(obj[()])}")
with h5py.File(sys.argv[1], "r") as f:
    visit("/", f)
    f.visititems(visit)
)PY";

TEST(H5md, ResumedAppendEqualsUninterruptedWriting) {
  ScratchDir dir;
  std::vector<Frame> frames;
  for (std::uint64_t k = 0; k < 5; ++k) frames.push_back(synthetic_frame(kGrains, k));
  const H5mdProvenance provenance{"Ada", "", "shields", "0.1.0"};

  H5mdWriter straight;
  straight.open(dir / "straight.h5", kGrains, frames[0].width, provenance);
  for (const auto& frame : frames) straight.append(frame);
  straight.close();

  {  // The run dies after writing frames 0..3; its last checkpoint was at step 10 (frame 1).
    H5mdWriter crashed;
    crashed.open(dir / "resumed.h5", kGrains, frames[0].width, provenance);
    for (std::size_t k = 0; k < 4; ++k) crashed.append(frames[k]);
  }
  H5mdWriter resumed;
  EXPECT_EQ(resumed.open_append(dir / "resumed.h5", frames[1].step), 2u);
  resumed.close();  // the truncation alone must already leave a consistent two-frame file
  EXPECT_EQ(h5md_frame_count(dir / "resumed.h5"), 2u);
  EXPECT_EQ(resumed.open_append(dir / "resumed.h5", frames[1].step), 2u);
  EXPECT_EQ(resumed.frame_count(), 2u);
  for (std::size_t k = 2; k < frames.size(); ++k) resumed.append(frames[k]);
  resumed.close();

  const auto a = testing::run_python(dir, kDumpScript, testing::quoted(dir / "straight.h5"));
  const auto b = testing::run_python(dir, kDumpScript, testing::quoted(dir / "resumed.h5"));
  ASSERT_EQ(a.status, 0) << a.output;
  ASSERT_EQ(b.status, 0) << b.output;
  EXPECT_NE(a.output.find("particles/all/position/value float64 (5, 50, 2)"), std::string::npos)
      << a.output.substr(0, 2000);
  EXPECT_EQ(a.output, b.output);
}

TEST(H5md, OpenAppendDropsAHalfWrittenFrame) {
  ScratchDir dir;
  const auto path = dir / "run.h5";
  std::vector<Frame> frames;
  for (std::uint64_t k = 0; k < 3; ++k) frames.push_back(synthetic_frame(kGrains, k));
  {
    H5mdWriter writer;
    writer.open(path, kGrains, frames[0].width, {});
    for (const auto& frame : frames) writer.append(frame);
  }
  {  // Simulate a crash in the middle of append(): only position got its fourth row.
    using namespace detail;
    H5Handle file = check_id(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose, "open");
    for (const char* name : {"step", "time", "value"}) {
      H5Handle dataset = open_dataset(file.get(), std::string("/particles/all/position/") + name);
      set_rows(dataset.get(), 4);
    }
  }
  H5mdWriter writer;
  EXPECT_EQ(writer.open_append(path, 1000), 3u);
  writer.close();
  EXPECT_EQ(h5md_frame_count(path), 3u);
  expect_same_frame(read_h5md_frame(path, 2), frames[2]);
}

TEST(H5md, AppendRejectsAFrameThatDoesNotMatchTheFile) {
  ScratchDir dir;
  H5mdWriter writer;
  const Frame frame = synthetic_frame(kGrains, 1);
  writer.open(dir / "run.h5", kGrains, frame.width, {});
  testing::expect_error_containing([&] { writer.append(synthetic_frame(kGrains - 1, 2)); },
                                   "49 grains");
  testing::expect_error_containing([&] { writer.append(synthetic_frame(kGrains, 2, true)); },
                                   "forces");
  Frame wider = frame;
  wider.width *= 2.0;
  testing::expect_error_containing([&] { writer.append(wider); }, "width");
  EXPECT_EQ(writer.frame_count(), 0u);
}

TEST(H5md, OpenAppendRejectsAMissingOrForeignFile) {
  ScratchDir dir;
  H5mdWriter writer;
  testing::expect_error_containing([&] { writer.open_append(dir / "absent.h5", 0); }, "absent.h5");
  testing::write_text(dir / "text.h5", "not hdf5\n");
  testing::expect_error_containing([&] { writer.open_append(dir / "text.h5", 0); },
                                   "not an HDF5 file");
}

}  // namespace
}  // namespace shields::trajectory

// Found by fuzz_h5md: a file whose datasets have rows of another shape than the reader's buffers
// made H5Dread write past them (AddressSanitizer: heap-buffer-overflow in H5Dread from read_row).
// Every row read now checks the dataset's row shape first; the crashing file is refused.
TEST(H5md, DatasetOfAnotherRowShapeIsRefusedNotReadPastItsBuffer) {
  const std::filesystem::path crash =
      std::filesystem::path(SHIELDS_SOURCE_DIR) / "tests/fuzz/corpus/fuzz_h5md/crash-row-shape";
  ASSERT_TRUE(std::filesystem::exists(crash));
  std::string what;
  try {
    namespace t = shields::trajectory;
    for (std::size_t k = 0; k < t::h5md_frame_count(crash); ++k) t::read_h5md_frame(crash, k);
  } catch (const std::runtime_error& e) {
    what = e.what();
  }
  EXPECT_FALSE(what.empty()) << "the malformed file was read without an error";
  std::cerr << what << "\n";
}
