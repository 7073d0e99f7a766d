// The VTK collection reader (trajectory/frame.pvd) and the frames it names: the input is the
// .pvd; the scratch directory beside it holds one valid frame, frame_000000000.vtp. The files it
// names are opened as every input is (regular files only, without blocking); those outside the
// scratch directory are not read here (a fuzzer would name any file of the machine).
#include <cstdint>

#include "fuzz_support.hpp"
#include "shields/base/error.hpp"
#include "shields/trajectory/vtk_reader.hpp"

namespace {

// A one-grain frame as vtk_writer.cpp writes it.
const char* kFrame =
    "<?xml version=\"1.0\"?>\n"
    "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
    "  <PolyData>\n"
    "    <FieldData>\n"
    "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">0</DataArray>\n"
    "      <DataArray type=\"Int64\" Name=\"step\" NumberOfTuples=\"1\" format=\"ascii\">0</DataArray>\n"
    "      <DataArray type=\"Float64\" Name=\"theta\" NumberOfTuples=\"1\" format=\"ascii\">0.3</DataArray>\n"
    "      <DataArray type=\"Float64\" Name=\"width\" NumberOfTuples=\"1\" format=\"ascii\">10</DataArray>\n"
    "    </FieldData>\n"
    "    <Piece NumberOfPoints=\"1\" NumberOfVerts=\"1\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n"
    "      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n"
    "        <DataArray type=\"Float64\" Name=\"radius\" format=\"ascii\">\n          0.5\n        </DataArray>\n"
    "        <DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n          0 0 0\n        </DataArray>\n"
    "        <DataArray type=\"Float64\" Name=\"phi\" format=\"ascii\">\n          0.5\n        </DataArray>\n"
    "        <DataArray type=\"Int64\" Name=\"id\" format=\"ascii\">\n          0\n        </DataArray>\n"
    "      </PointData>\n"
    "      <Points>\n"
    "        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\">\n          1 0.5 0\n        </DataArray>\n"
    "      </Points>\n"
    "    </Piece>\n"
    "  </PolyData>\n"
    "</VTKFile>\n";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool frame_written = [] {
    const auto f = shields::fuzz::scratch("frame_000000000.vtp");
    const std::string text = kFrame;
    shields::fuzz::write_scratch(f.filename().string(),
                                 reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
    return true;
  }();
  (void)frame_written;
  const auto pvd = shields::fuzz::write_scratch("frame.pvd", data, size);
  try {
    for (const auto& file : shields::trajectory::vtk_series_files(pvd)) {
      if (file.parent_path() != pvd.parent_path()) continue;
      try {
        shields::trajectory::read_vtp(file);
      } catch (const shields::Error&) {
      }
    }
  } catch (const shields::Error&) {
  }
  return 0;
}
